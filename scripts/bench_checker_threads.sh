#!/usr/bin/env bash
# Threads per learned engine call, side by side: two scn_server processes
# with the same workers, one at --checker-threads 1 (what the server gave
# each call when it split the cores among its workers) and one at
# --checker-threads 0 (every core, the default), asked in turn by
# scn_loadtest with one client (a planner waiting on its policy call) and
# with several (a loaded service). Rounds alternate the two servers.
#
#   scripts/bench_checker_threads.sh [ROUNDS (3)] [MODE (trajectory|stream|robot)] [SECONDS (5)]
# Prints one line per round, client count and server; run under nice -n 19
# on a shared machine and compare medians of the rounds.
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS="${1:-3}"
MODE="${2:-trajectory}"
SECONDS_EACH="${3:-5}"
BUILD="${SCN_BUILD_DIR:-build}"
MODEL="${SCN_MODEL:-models/compact-v2/model.scnmodel}"
DIR="$(mktemp -d)"
PIDS=()
trap 'kill "${PIDS[@]}" 2>/dev/null; wait 2>/dev/null; rm -rf "$DIR"' EXIT
start() {  # name checker-threads
  "$BUILD/server/scn_server" --listen 127.0.0.1:0 --metrics-listen "" --port-file "$DIR/$1.port" \
    --checkers learned --model "$MODEL" --workers 2 --checker-threads "$2" --no-log-requests \
    > "$DIR/$1.log" 2>&1 &
  PIDS+=($!)
  for _ in $(seq 1 300); do [ -s "$DIR/$1.port" ] && break; sleep 0.1; done
  grep -o 'grpc=[0-9]*' "$DIR/$1.port" | cut -d= -f2
}
P_ONE=$(start one 1)
P_ALL=$(start all 0)
BATCH=()
[ "$MODE" = stream ] && BATCH=(-b 4096)
for ((r = 1; r <= ROUNDS; ++r)); do
  for c in 1 4; do
    for s in one all; do
      port=$P_ONE; [ $s = all ] && port=$P_ALL
      line=$("$BUILD/bench/load/scn_loadtest" --service "127.0.0.1:$port" --mode "$MODE" -c "$c" \
        -z "$SECONDS_EACH" --warmup 1 "${BATCH[@]}" 2>&1 | grep -E '^  (rate|latency)' | tr -s ' ' | tr '\n' ' ')
      echo "round $r clients $c threads-per-call $([ $s = one ] && echo 1 || echo all):$line"
    done
  done
done
