#!/usr/bin/env bash
# One MPPI policy call in process and through a local scn_server, side by
# side in one run (scn bench-mppi --target): the learned checker (the
# shipped model) in both, the server with one worker so that its engine
# call gets both cores as the in-process call does. Rows: every scorer
# through the trajectory query and through the configuration path it
# replaced; columns split a call into the client's encode and decode and the
# server's kinematics and scoring.
#
#   scripts/bench_policy_call.sh [REPEATS (default 7)] [JSON (default /tmp/scn_policy_call.json)]
# Run after scripts/build.sh; under nice -n 19 on a shared machine. Extra
# arguments after the two go to scn bench-mppi (e.g. --weighted).
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS="${1:-7}"
JSON="${2:-/tmp/scn_policy_call.json}"
shift $(( $# > 2 ? 2 : $# ))
BUILD="${SCN_BUILD_DIR:-build}"
MODEL="${SCN_MODEL:-models/compact-v2/model.scnmodel}"
PORTS="$(mktemp)"
"$BUILD/server/scn_server" --listen 127.0.0.1:0 --metrics-listen "" --port-file "$PORTS" \
  --checkers learned --model "$MODEL" --workers 1 --no-log-requests > /tmp/scn_policy_call_server.log 2>&1 &
SERVER=$!
trap 'kill $SERVER 2>/dev/null; wait $SERVER 2>/dev/null; rm -f "$PORTS"' EXIT
for _ in $(seq 1 200); do
  [ -s "$PORTS" ] && break
  sleep 0.1
done
PORT="$(grep -o 'grpc=[0-9]*' "$PORTS" | cut -d= -f2 || true)"
[ -n "$PORT" ] || PORT="$(head -1 "$PORTS" | tr -dc 0-9)"
"$BUILD/tools/scn/scn" bench-mppi --model "$MODEL" --target "127.0.0.1:$PORT" \
  --repeats "$REPEATS" --no-scaling --json "$JSON" "$@"
