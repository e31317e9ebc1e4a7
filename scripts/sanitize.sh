#!/usr/bin/env bash
# Builds the whole project and its test suite with gcc's AddressSanitizer and
# UndefinedBehaviorSanitizer into ./build-asan and runs ctest there.
#
#   scripts/sanitize.sh [--no-test] [ctest args...]   everything, then ctest
#   scripts/sanitize.sh --tests NAME...               only these test executables
#                                                     (e.g. scn_geometry_test), run
#                                                     directly from the repo root
#
# -O1 keeps the run time bearable; asserts stay on (no NDEBUG) so Eigen's
# range checks run too. Any UB report or ASan error fails its test
# (halt_on_error); leaks are reported at exit and fail the test unless listed,
# with a reason, in fuzz/lsan.supp.
set -euo pipefail
cd "$(dirname "$0")/.."

run_tests=1
only=()
if [ "${1:-}" = "--no-test" ]; then run_tests=0; shift; fi
if [ "${1:-}" = "--tests" ]; then shift; only=("$@"); set --; fi

SAN_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build-asan -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_CXX_FLAGS="${SAN_FLAGS}" -DCMAKE_C_FLAGS="${SAN_FLAGS}" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
cmake --build build-asan --parallel "$(nproc)" ${only[@]+--target "${only[@]}"}
[ "${run_tests}" = 1 ] || exit 0

root="$(pwd)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=0:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=${root}/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=${root}/fuzz/ubsan.supp"
if [ ${#only[@]} -eq 0 ]; then
  ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" "$@"
  exit $?
fi
failed=()
for t in "${only[@]}"; do
  bin=$(find build-asan/tests -name "${t}" -type f -perm -u+x | head -n 1)
  echo "sanitize: ${t}"
  "${bin}" --gtest_brief=1 || failed+=("${t}")
done
[ ${#failed[@]} -eq 0 ] || { echo "sanitize: failed: ${failed[*]}"; exit 1; }
