#!/usr/bin/env bash
# What --record costs an episode: the main job's episode (scripts/demo.sh:
# one scene of 6 objects, seed 1, the learned checker) run REPEATS times
# without and with the planner's --record, alternately, on one machine.
# Prints each run's episode wall time (report.json wall_s), the medians and
# their ratio, and the recorder's own time on the episode's thread (the
# planner's "recording took" line) as a share of the episode.
#
#   scripts/record_overhead.sh [REPEATS (default 3)] [OUT (default /tmp/scn_record_overhead)]
# Run after scripts/build.sh; under nice -n 19 on a shared machine.
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS="${1:-3}"
OUT="${2:-/tmp/scn_record_overhead}"
BENCH="${SCN_BUILD_DIR:-build}/bench/rearrange/scn_bench_rearrange"
MODEL="${SCN_MODEL:-models/compact-v2/model.scnmodel}"
rm -rf "$OUT"
mkdir -p "$OUT"
for i in $(seq 1 "$REPEATS"); do
  for mode in plain record; do
    dir="$OUT/$mode-$i"
    extra=()
    if [ "$mode" = record ]; then extra=(--record "$dir/mcap"); fi
    "$BENCH" --scenes 1 --objects-per-scene 6 --seed 1 --checkers learned --model "$MODEL" \
      --out "$dir" "${extra[@]}" > "$dir.log" 2>&1
  done
done
python3 - "$OUT" "$REPEATS" <<'PY'
import json, re, statistics, sys
out, n = sys.argv[1], int(sys.argv[2])
walls = {"plain": [], "record": []}
shares = []
for i in range(1, n + 1):
    for mode in walls:
        d = f"{out}/{mode}-{i}/learned-default/scene-0"
        wall = json.load(open(f"{d}/report.json"))["wall_s"]
        walls[mode].append(wall)
        line = ""
        if mode == "record":
            log = open(f"{d}/planner.log").read()
            m = re.search(r"recording took ([0-9.]+) s of the episode's ([0-9.]+) s", log)
            shares.append(float(m.group(1)) / wall)
            line = f"  recorder {float(m.group(1)):.3f} s ({100 * shares[-1]:.2f}%)"
        print(f"run {i} {mode:6s} episode {wall:.2f} s{line}")
p, r = statistics.median(walls["plain"]), statistics.median(walls["record"])
print(f"median episode wall time: {p:.2f} s without --record, {r:.2f} s with ({100 * (r / p - 1):+.1f}%)")
print(f"median recorder time on the episode thread: {100 * statistics.median(shares):.2f}% of the episode")
PY
