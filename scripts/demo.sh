#!/usr/bin/env bash
# The main job: installs the dependencies, builds, and runs the whole system
# on built-in defaults. The collision service (scn_server, the shipped
# model), the simulated Franka workcell (scn_sim_driver, a seeded table of
# procedural objects) and the planner (scn_planner: perception, grasp and
# placement selection, MPPI) run as three processes on loopback, and the
# planner rearranges the table. Progress and a summary (objects grasped and
# placed, collisions the simulator counted, times) are printed; the run's
# pictures go to demo/ (demo/sheet.png: the scene, the perceived cloud, the
# chosen grasp, the MPPI rollouts, the table after), and the episode is
# recorded as demo/episode.mcap (scn_planner --record, Foxglove schemas) for
# Foxglove, Lichtblick or `build/tools/scn/scn view demo/episode.mcap`.
#
#   scripts/demo.sh [--objects N] [--seed S] [--checker NAME]
#
# The collision service alone (upload, stream queries, agreement with FCL):
# scripts/query_demo.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

OBJECTS=6
SEED=1
CHECKER=learned
while [ $# -gt 0 ]; do
  case "$1" in
    --objects) OBJECTS="$2"; shift 2 ;;
    --seed) SEED="$2"; shift 2 ;;
    --checker) CHECKER="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done

bash scripts/install_deps.sh
bash scripts/build.sh

MODEL="${SCN_MODEL:-models/compact-v2/model.scnmodel}"
OUT=demo
rm -rf "$OUT/$CHECKER-default" "$OUT/recordings/$CHECKER-default"
./build/bench/rearrange/scn_bench_rearrange --scenes 1 --objects-per-scene "$OBJECTS" --seed "$SEED" \
  --checkers "$CHECKER" --model "$MODEL" --pictures --out "$OUT" --record "$OUT/recordings"
EPISODE="$OUT/$CHECKER-default/scene-0"
cp "$EPISODE/sheet.png" "$OUT/sheet.png"
cp "$OUT/recordings/$CHECKER-default/scene-0.mcap" "$OUT/episode.mcap"
echo
echo "planner log and report: $EPISODE/planner.log, $EPISODE/report.json"
echo "pictures: $OUT/sheet.png (and every step in $EPISODE/)"
echo "recording: $OUT/episode.mcap (build/tools/scn/scn view $OUT/episode.mcap, or open it in Foxglove)"
