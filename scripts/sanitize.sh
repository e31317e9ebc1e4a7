#!/usr/bin/env bash
# Builds the whole project and its test suite with gcc's AddressSanitizer and
# UndefinedBehaviorSanitizer into ./build-asan and runs ctest there.
#
#   scripts/sanitize.sh [--no-test] [ctest args...]
#
# -O1 keeps the run time bearable; asserts stay on (no NDEBUG) so Eigen's
# range checks run too. Any UB report or ASan error fails its test
# (halt_on_error); leaks are reported at exit and fail the test unless listed,
# with a reason, in fuzz/lsan.supp.
set -euo pipefail
cd "$(dirname "$0")/.."

run_tests=1
if [ "${1:-}" = "--no-test" ]; then run_tests=0; shift; fi

SAN_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build-asan -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_CXX_FLAGS="${SAN_FLAGS}" -DCMAKE_C_FLAGS="${SAN_FLAGS}" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
cmake --build build-asan --parallel "$(nproc)"
[ "${run_tests}" = 1 ] || exit 0

root="$(pwd)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=0:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=${root}/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=${root}/fuzz/ubsan.supp"
ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" "$@"
