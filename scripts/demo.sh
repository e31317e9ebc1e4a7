#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the main job on built-in
# defaults: a generated table scene, its depth render, and labelled
# collision queries printed and drawn (PNGs in ./demo).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
./build/tools/scn/scn demo --out demo
