#!/usr/bin/env bash
# CPU and GPU figures side by side for the learned model, on a machine with
# an NVIDIA GPU and a CUDA build of libtorch (Debian's libtorch is CPU-only).
# Builds only the `scn` tool (the engine and its benchmark, no gRPC service,
# no tests) in build-gpu/ against that libtorch, then runs
# `scn bench-engine --libtorch` twice: the libtorch forward on the CPU and on
# CUDA, next to the torch-free CPU engine the service runs.
#
#   LIBTORCH=/opt/libtorch scripts/gpu_bench.sh [model-file]
#
# LIBTORCH: an unpacked libtorch-cxx11-abi-shared-with-deps-<ver>+cu<ver>
# archive (any libtorch whose TorchConfig.cmake finds CUDA). Without a model
# file the benchmark uses random weights of the default preset (timings
# only). Nothing in the repository's build or tests needs this script or a
# GPU; it has not been run here (no GPU on the build machines).
set -euo pipefail
cd "$(dirname "$0")/.."
: "${LIBTORCH:?set LIBTORCH to a CUDA libtorch (unpacked archive folder)}"
MODEL=${1:-}
BUILD=${BUILD:-build-gpu}
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader

cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$LIBTORCH" -DSCN_BUILD_SERVICE=OFF -DSCN_BUILD_TESTS=OFF \
  >"$BUILD.configure.log" 2>&1 \
  || { tail -30 "$BUILD.configure.log"; exit 1; }
# A CPU-only libtorch is caught by the CUDA run itself: CollisionNet answers
# FailedPrecondition "this libtorch has no usable CUDA device".
ninja -C "$BUILD" -j"$(nproc)" scn

model_args=()
[ -n "$MODEL" ] && model_args=(--model "$MODEL")
common=(bench-engine "${model_args[@]}" --libtorch --precision float32 --max-batch 65536
        --threads "$(nproc)")
export LD_LIBRARY_PATH="$LIBTORCH/lib:${LD_LIBRARY_PATH:-}"
"$BUILD/tools/scn/scn" "${common[@]}" --libtorch-device cpu --json "$BUILD/bench_cpu.json" \
  | tee "$BUILD/bench_cpu.txt"
"$BUILD/tools/scn/scn" "${common[@]}" --libtorch-device cuda --json "$BUILD/bench_cuda.json" \
  | tee "$BUILD/bench_cuda.txt"

python3 - "$BUILD/bench_cpu.json" "$BUILD/bench_cuda.json" <<'PY'
import json, sys
cpu, gpu = (json.load(open(p)) for p in sys.argv[1:])
print()
print(f"{'':44} {'CPU':>12} {'CUDA':>12}")
for key, label in (("encode_scene_object_and_1_query_ms", "libtorch: encode scene+object, 1 query (ms)"),
                   ("us_per_query_16k", "libtorch: us/query, 16k batch")):
    print(f"{label:44} {cpu['libtorch'][key]:>12.3f} {gpu['libtorch'][key]:>12.3f}")
print("torch-free CPU engine (the service's learned checker): see the per-batch lines above")
PY
