#!/usr/bin/env bash
# Configures and builds autodig (Release) into build/; binaries land in build/bin/.
# Extra arguments go to CMake's configure step (e.g. -DAUTODIG_SIM=OFF).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${AUTODIG_BUILD_DIR:-build}
JOBS=${AUTODIG_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
echo "build: binaries in $BUILD_DIR/bin/"
