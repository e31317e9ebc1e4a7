#!/usr/bin/env bash
# CPU and GPU figures side by side for the learned checker, on a machine with
# an NVIDIA GPU and a CUDA build of libtorch (Debian's libtorch is CPU-only).
# Builds in build-gpu/ against that libtorch, without tests: the `scn` tool
# and `scn_server` with the libtorch learned checker (SCN_LIBTORCH_CHECKER,
# on by itself when libtorch has CUDA). Then, in one run on one machine:
#   1. the device checker's own tests (scn_checkers_torch_test, CUDA included);
#   2. `scn bench-engine --libtorch`: the network forward on libtorch CPU and
#      CUDA next to the torch-free CPU engine;
#   3. `scn bench-robot --methods learned`: Panda configurations scored by
#      the served checker's code path (the catalogue's "learned") with
#      --learned-device cpu (the engine) and cuda: accuracy must match, the
#      time per configuration is the figure to compare;
#   4. a served check: scn_server with learned:device=cuda answering
#      scn_loadtest (64-pose and 4096-pose requests), next to the CPU engine.
#
#   LIBTORCH=/opt/libtorch scripts/gpu_bench.sh [model-file]
#
# LIBTORCH: an unpacked libtorch-cxx11-abi-shared-with-deps-<ver>+cu<ver>
# archive (any libtorch whose TorchConfig.cmake finds CUDA). The model file
# defaults to the shipped models/compact-v2/model.scnmodel. Nothing in the
# repository's build or tests needs this script or a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
: "${LIBTORCH:?set LIBTORCH to a CUDA libtorch (unpacked archive folder)}"
MODEL=${1:-models/compact-v2/model.scnmodel}
BUILD=${BUILD:-build-gpu}
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader

cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$LIBTORCH" -DSCN_BUILD_TESTS=ON -DSCN_LIBTORCH_CHECKER=ON \
  >"$BUILD.configure.log" 2>&1 \
  || { tail -30 "$BUILD.configure.log"; exit 1; }
ninja -C "$BUILD" -j"$(nproc)" scn scn_server scn_loadtest scn_checkers_torch_test
export LD_LIBRARY_PATH="$LIBTORCH/lib:${LD_LIBRARY_PATH:-}"
scn="$BUILD/tools/scn/scn"

echo "== 1. device checker tests (CUDA must run, not skip)"
"$BUILD/tests/checkers/scn_checkers_torch_test" --gtest_filter='TorchChecker*'

echo "== 2. network forward"
common=(bench-engine --model "$MODEL" --libtorch --precision float32 --max-batch 65536
        --threads "$(nproc)")
"$scn" "${common[@]}" --libtorch-device cpu --json "$BUILD/bench_cpu.json" | tee "$BUILD/bench_cpu.txt"
"$scn" "${common[@]}" --libtorch-device cuda --json "$BUILD/bench_cuda.json" | tee "$BUILD/bench_cuda.txt"

echo "== 3. robot configurations through the catalogue's learned checker"
for device in cpu cuda; do
  "$scn" bench-robot --model "$MODEL" --methods learned --scenes 4 --ik-configs 2000 \
    --random-configs 2000 --learned-device "$device" --json "$BUILD/robot_$device.json" \
    | grep -E '^\| (method|learned) ' | head -2
done

echo "== 4. served: scn_server learned (CPU engine) vs learned:device=cuda"
for device in cpu cuda; do
  ports="$BUILD/ports_$device"
  rm -f "$ports"
  "$BUILD/server/scn_server" --listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0 \
    --port-file "$ports" --no-log-requests --checkers learned --model "$MODEL" \
    --checker-param "learned.device=$device" >"$BUILD/server_$device.log" 2>&1 &
  pid=$!
  for _ in $(seq 600); do grep -q metrics= "$ports" 2>/dev/null && break; sleep 0.1; done
  grep -q grpc= "$ports" 2>/dev/null || { cat "$BUILD/server_$device.log"; exit 1; }
  addr="127.0.0.1:$(sed -n 's/^grpc=//p' "$ports")"
  for poses in 64 4096; do
    echo "-- device=$device, $poses poses a request"
    "$BUILD/bench/load/scn_loadtest" --target "$addr" -b "$poses" -z 10 -c 4 | tail -6
  done
  kill -TERM "$pid"; wait "$pid" || true
done

python3 - "$BUILD/bench_cpu.json" "$BUILD/bench_cuda.json" <<'PY'
import json, sys
cpu, gpu = (json.load(open(p)) for p in sys.argv[1:])
print()
print(f"{'':44} {'CPU':>12} {'CUDA':>12}")
for key, label in (("encode_scene_object_and_1_query_ms", "libtorch: encode scene+object, 1 query (ms)"),
                   ("us_per_query_16k", "libtorch: us/query, 16k batch")):
    print(f"{label:44} {cpu['libtorch'][key]:>12.3f} {gpu['libtorch'][key]:>12.3f}")
PY
