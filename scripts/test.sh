#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (fast and `slow` labels).
# Set AUTODIG_TEST_FAST=1 to skip the tests labelled slow (end-to-end runs of several seconds
# each; `ctest --test-dir build -N -L slow` lists them).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
BUILD_DIR=${AUTODIG_BUILD_DIR:-build}
args=(--test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" --timeout 900)
if [ "${AUTODIG_TEST_FAST:-0}" = "1" ]; then args+=(-LE slow); fi
ctest "${args[@]}"
