#!/usr/bin/env bash
# libFuzzer targets for the project's parsers of outside input (fuzz/,
# docs/reliability.md). Builds them with clang into ./build-fuzz first.
#
#   scripts/fuzz.sh [--minutes N] [--parallel J] [target...]
#       fuzz each target for N minutes (default 1), J targets at a time
#       (default 1); new inputs that add coverage are merged into
#       fuzz/corpus/<target>/, crashes are saved in build-fuzz/crashes/<target>/
#   scripts/fuzz.sh --regress [target...]
#       run every corpus input once through its target (CI); fails on a crash
#   scripts/fuzz.sh --seed
#       rewrite the seed files (fuzz/corpus/*/seed_*) with the project's writers
#
# Targets default to all of them (build-fuzz/fuzz/targets.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"

mode=fuzz
minutes=1
parallel=1
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes="$2"; shift 2 ;;
    --parallel) parallel="$2"; shift 2 ;;
    --regress) mode=regress; shift ;;
    --seed) mode=seed; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done

build=build-fuzz
if [ ! -f "${build}/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S . -B "${build}" -G Ninja -DSCN_BUILD_FUZZ=ON -DSCN_BUILD_TESTS=OFF
fi
cmake --build "${build}" --parallel "$(nproc)"

if [ "${mode}" = seed ]; then
  "${build}/fuzz/fuzz_make_seeds" fuzz/corpus
  exit 0
fi
if [ ${#targets[@]} -eq 0 ]; then mapfile -t targets < "${build}/fuzz/targets.txt"; fi

# Leaks in a parser are bugs too; UB aborts (see fuzz/CMakeLists.txt).
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1"

if [ "${mode}" = regress ]; then
  failed=()
  for t in "${targets[@]}"; do
    n=$(find "fuzz/corpus/${t}" -type f | wc -l)
    if "${build}/fuzz/${t}" -runs=0 "fuzz/corpus/${t}" > "${build}/fuzz/${t}.regress.log" 2>&1; then
      echo "fuzz regress: ${t}: ${n} inputs ok"
    else
      echo "fuzz regress: ${t}: FAILED (log follows)"
      tail -40 "${build}/fuzz/${t}.regress.log"
      failed+=("${t}")
    fi
  done
  [ ${#failed[@]} -eq 0 ] || { echo "fuzz regress failed: ${failed[*]}"; exit 1; }
  exit 0
fi

seconds=$(( minutes * 60 ))
fuzz_one() {
  local t="$1"
  local work="${root}/${build}/fuzz-work/${t}" crashes="${root}/${build}/crashes/${t}"
  rm -rf "${work}"
  mkdir -p "${work}/new" "${crashes}"
  local rc=0
  # New inputs go to work/new (the first corpus directory); the checked-in
  # corpus is only read here and gains inputs through the merge below.
  nice -n 10 "${build}/fuzz/${t}" -max_total_time="${seconds}" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="${crashes}/" "${work}/new" "fuzz/corpus/${t}" \
    > "${work}/fuzz.log" 2>&1 || rc=$?
  "${build}/fuzz/${t}" -merge=1 "fuzz/corpus/${t}" "${work}/new" > "${work}/merge.log" 2>&1 || true
  local execs
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "${work}/fuzz.log" | grep -o '[0-9]*$' || echo "?")
  if [ ${rc} -eq 0 ]; then
    echo "fuzz: ${t}: ${execs} executions in ${minutes} min, no crash; corpus $(ls "fuzz/corpus/${t}" | wc -l) files"
  else
    echo "fuzz: ${t}: CRASH after ${execs} executions; input in ${crashes}, log ${work}/fuzz.log"
    grep -m1 -E 'ERROR: |runtime error|contract violated|out-of-memory|timeout' "${work}/fuzz.log" || true
    return 1
  fi
}

status=0
running=0
for t in "${targets[@]}"; do
  fuzz_one "${t}" &
  running=$((running + 1))
  if [ ${running} -ge "${parallel}" ]; then wait -n || status=1; running=$((running - 1)); fi
done
while [ ${running} -gt 0 ]; do wait -n || status=1; running=$((running - 1)); done
exit ${status}
