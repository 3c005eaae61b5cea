#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (fast and `slow` labels).
# Set AUTODIG_TEST_FAST=1 to skip the tests labelled slow (end-to-end runs of several seconds
# each; `ctest --test-dir build -N -L slow` lists them).
#
#   scripts/test.sh              Release build in build/, every test
#   scripts/test.sh --sanitize   AddressSanitizer + UndefinedBehaviorSanitizer build in
#                                build-asan/ (without the libtorch ACT parts, whose prebuilt
#                                library is not instrumented), the fast tests; any report fails
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
if [ "${1:-}" = "--sanitize" ]; then
  export AUTODIG_BUILD_DIR=${AUTODIG_BUILD_DIR:-build-asan}
  san="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
  cmake -S . -B "$AUTODIG_BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAUTODIG_ACT=OFF \
    -DCMAKE_CXX_FLAGS="$san" -DCMAKE_C_FLAGS="$san" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
  cmake --build "$AUTODIG_BUILD_DIR" -j "${AUTODIG_JOBS:-$(nproc)}"
  # Leak checking stays on; the drivers' own one-time allocations at exit are not ours to fix,
  # so suppressions may be listed in scripts/lsan.supp.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  [ -f scripts/lsan.supp ] && export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan.supp}
  ctest --test-dir "$AUTODIG_BUILD_DIR" --output-on-failure -j "$(nproc)" --timeout 1800 -LE slow
  exit $?
fi
scripts/build.sh
BUILD_DIR=${AUTODIG_BUILD_DIR:-build}
args=(--test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" --timeout 900)
if [ "${AUTODIG_TEST_FAST:-0}" = "1" ]; then args+=(-LE slow); fi
ctest "${args[@]}"
