#!/usr/bin/env bash
# The collision service on its own (the main job, scripts/demo.sh, runs the
# whole system). Installs the dependencies, builds, and:
#   1. generates a table scene, renders it, labels 2,048 queries with FCL,
#      and writes pictures, clouds, poses and labels into ./demo;
#   2. starts the collision service with the shipped model on loopback;
#   3. uploads that scene and object with the client, streams the queries,
#      and prints a summary with timings and agreement with the labels.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh

MODEL="${SCN_MODEL:-models/compact-v2/model.scnmodel}"
OUT=demo
mkdir -p "$OUT"
./build/tools/scn/scn demo --out "$OUT"

rm -f "$OUT/ports"
./build/server/scn_server --checkers learned --model "$MODEL" \
  --listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0 --port-file "$OUT/ports" \
  --no-log-requests > "$OUT/server.log" 2>&1 &
SERVER=$!
trap 'kill -TERM $SERVER 2>/dev/null; wait $SERVER 2>/dev/null || true' EXIT
for _ in $(seq 1 600); do
  [ -f "$OUT/ports" ] && break
  kill -0 $SERVER 2>/dev/null || { cat "$OUT/server.log"; exit 1; }
  sleep 0.1
done
PORT=$(sed -n 's/^grpc=//p' "$OUT/ports")
echo "collision service on 127.0.0.1:$PORT (model $MODEL)"
./build/client/scn_client --target "127.0.0.1:$PORT" demo --batch 256 \
  --scene-file "$OUT/scene_cloud.ply" --object-file "$OUT/object_cloud.ply" \
  --poses-file "$OUT/poses.csv" --labels-file "$OUT/labels.txt"
