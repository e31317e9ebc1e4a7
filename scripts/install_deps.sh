#!/usr/bin/env bash
# Installs every Debian 12 package the project builds, tests and runs with.
# Idempotent: packages already present are skipped by apt. Used by README,
# Dockerfile and CI alike, so the three never drift apart.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # core numerics, geometry, rendering
  libeigen3-dev libfcl-dev libccd-dev libembree-dev libqhull-dev libzstd-dev libpng-dev zlib1g-dev
  # model
  libtorch-dev libopenblas0-openmp
  # service
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  libabsl-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libcli11-dev
  prometheus-cpp-dev libxxhash-dev
  # perception (RANSAC plane, clustering, normals)
  libpcl-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # fuzzing (scripts/fuzz.sh): clang with libFuzzer
  clang libfuzzer-14-dev
  # the Python client package (client/python): its runtime, the example's
  # chart, the pytest suite and its pip-install check (venv)
  python3 python3-grpcio python3-grpc-tools python3-protobuf python3-numpy
  python3-matplotlib python3-pytest python3-venv
  # scale-out: the nginx balancer (deploy/nginx, loopback test) and the
  # Kubernetes manifest check (tests/scaleout/k8s_check.py)
  nginx-light python3-yaml
  # episode recordings: Node runs the independent MCAP reader test and
  # esbuild bundles the viewer (viewer/); headless Chromium tests the viewer
  nodejs esbuild chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
else
  echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The viewer's and the reader test's npm packages, exactly as
# viewer/package-lock.json pins them (Debian's npm where node came without
# one); nothing is fetched at build or test time. Skipped where the script
# runs without the tree (the Dockerfile's first layer).
if ! command -v npm >/dev/null 2>&1; then
  $SUDO apt-get install -y -qq --no-install-recommends npm
fi
viewer="$(dirname "$0")/../viewer"
if [ -f "$viewer/package-lock.json" ] &&
   [ ! "$viewer/node_modules/.package-lock.json" -nt "$viewer/package-lock.json" ]; then
  echo "install_deps: npm ci in viewer/"
  (cd "$viewer" && npm ci --no-audit --no-fund --loglevel=error)
fi
