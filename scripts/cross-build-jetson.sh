#!/usr/bin/env bash
# Cross-compiles the deployment binaries (autodig-deploy, autodig-emulator) for the Jetson
# (aarch64) with -DAUTODIG_SIM=OFF, and checks them under qemu-aarch64.
#   scripts/cross-build-jetson.sh [--test] [BUILD_DIR]     (BUILD_DIR defaults to build-aarch64)
# Installs what is missing (idempotent): the cross compilers, qemu-user and mmdebstrap on the host,
# and an aarch64 sysroot of Debian 12 arm64 packages at $AUTODIG_AARCH64_SYSROOT
# (default /opt/autodig/sysroot-aarch64). A sysroot, not `dpkg --add-architecture arm64` on the
# host: libopencv-dev and libyaml-cpp-dev are not Multi-Arch: same, so their :arm64 packages would
# remove the amd64 ones the native build uses.
# Then: configure, build, `file` and NEEDED of both binaries, `--help` of both under qemu, and one
# end-to-end run: the aarch64 emulator and the aarch64 `autodig-deploy check` on its pty.
# --test also builds and runs the deploy-side ctest suite under qemu.
set -euo pipefail
cd "$(dirname "$0")/.."

RUN_TESTS=0
BUILD_DIR=build-aarch64
for a in "$@"; do
  case "$a" in
    --test) RUN_TESTS=1 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "cross-build-jetson: unknown option '$a' (expected --test or a build directory)" >&2; exit 2 ;;
    *) BUILD_DIR=$a ;;
  esac
done
SYSROOT=${AUTODIG_AARCH64_SYSROOT:-/opt/autodig/sysroot-aarch64}
JOBS=${AUTODIG_JOBS:-$(nproc)}
SUITE=bookworm
MIRROR=${AUTODIG_DEBIAN_MIRROR:-http://deb.debian.org/debian}
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

# --- host packages ------------------------------------------------------------------------------
HOST_PACKAGES=(cmake crossbuild-essential-arm64 qemu-user mmdebstrap file binutils)
t0=$SECONDS
missing=()
for p in "${HOST_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "cross: all ${#HOST_PACKAGES[@]} host packages present"
else
  echo "cross: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
    -o DPkg::Lock::Timeout=600 "${missing[@]}"
fi

# Makes an extracted tree usable as a sysroot and as qemu's -L root. Idempotent.
fix_sysroot() {
  local root=$1 l dest
  # Absolute symlinks (libm.so -> /lib/aarch64-linux-gnu/...) would resolve on the host: point
  # them inside the sysroot, relatively.
  while IFS= read -r -d '' l; do
    dest=$(readlink "$l")
    $SUDO ln -sfn "$(realpath -m --relative-to="$(dirname "$l")" "$root$dest")" "$l"
  done < <(find "$root" -type l -lname '/*' -print0)
  # Some CMake package files name /usr/include and /usr/lib/... absolutely (urdfdom,
  # urdfdom_headers, console_bridge): prefix ${CMAKE_SYSROOT} so they resolve inside the sysroot.
  find "$root/usr/lib" "$root/usr/share" -name '*.cmake' -print0 |
    { xargs -0 grep -lZE '["; ]/usr/(include|lib)' || true; } |
    xargs -0 -r $SUDO sed -i -E 's#(["; ])/usr/(include|lib)#\1${CMAKE_SYSROOT}/usr/\2#g'
  # BLAS/LAPACK reach usr/lib/<triplet> through update-alternatives in their maintainer scripts,
  # which extraction does not run (libopencv_core needs libblas.so.3 and liblapack.so.3).
  local lib=$root/usr/lib/aarch64-linux-gnu so
  for so in "$lib"/blas/libblas.so.3 "$lib"/lapack/liblapack.so.3; do
    [ -e "$so" ] && [ ! -e "$lib/$(basename "$so")" ] &&
      $SUDO ln -s "$(basename "$(dirname "$so")")/$(basename "$so")" "$lib/$(basename "$so")"
  done
  # qemu -L serves every path that exists under the root from there: the sysroot's own /dev
  # (device nodes that fail with ENODEV, e.g. /dev/ptmx) and /tmp would shadow the host's.
  $SUDO rm -rf "$root/dev" "$root/tmp" "$root/proc" "$root/sys" "$root/run"
}

# --- aarch64 sysroot ----------------------------------------------------------------------------
# What the deploy side links (top-level CMakeLists.txt), plus the C/C++ runtime and GTest.
SYSROOT_PACKAGES=(libc6-dev libstdc++-12-dev libeigen3-dev liburdfdom-dev libyaml-cpp-dev
                  libnlopt-cxx-dev libopencv-dev libgtest-dev)
STAMP="$SYSROOT/.autodig-sysroot"
want="$SUITE ${SYSROOT_PACKAGES[*]}"
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then
  echo "cross: sysroot $SYSROOT present"
  fix_sysroot "$SYSROOT"
else
  echo "cross: building sysroot $SYSROOT (Debian $SUITE arm64: ${SYSROOT_PACKAGES[*]})"
  tmp="$SYSROOT.tmp.$$"
  $SUDO rm -rf "$tmp"
  $SUDO mkdir -p "$(dirname "$SYSROOT")"
  # extract: unpack the packages and their dependencies, run no maintainer scripts (no emulation).
  include=$(IFS=,; echo "${SYSROOT_PACKAGES[*]}")
  $SUDO mmdebstrap --quiet --mode=root --variant=extract --arch=arm64 --include="$include" \
    "$SUITE" "$tmp" "$MIRROR"
  fix_sysroot "$tmp"
  echo "$want" | $SUDO tee "$tmp/.autodig-sysroot" >/dev/null
  $SUDO rm -rf "$SYSROOT"
  $SUDO mv "$tmp" "$SYSROOT"
fi
echo "cross: install $((SECONDS - t0)) s, sysroot $(du -sh "$SYSROOT" | cut -f1)"

# --- configure and build ------------------------------------------------------------------------
t0=$SECONDS
tests=OFF
[ "$RUN_TESTS" = 1 ] && tests=ON
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DAUTODIG_SIM=OFF \
  -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/toolchains/aarch64-linux-gnu.cmake" \
  -DAUTODIG_AARCH64_SYSROOT="$SYSROOT" -DAUTODIG_BUILD_TESTS=$tests >/dev/null
targets=(autodig-deploy autodig-emulator)
# With AUTODIG_SIM=OFF the whole tree is the deploy side: its tests are every target.
[ "$RUN_TESTS" = 1 ] && targets=(all)
cmake --build "$BUILD_DIR" -j "$JOBS" --target "${targets[@]}"
echo "cross: build $((SECONDS - t0)) s (${targets[*]}, -j $JOBS)"

# --- what was built -----------------------------------------------------------------------------
QEMU=(qemu-aarch64 -L "$SYSROOT")
for b in autodig-deploy autodig-emulator; do
  bin="$BUILD_DIR/bin/$b"
  file -b "$bin" | sed "s#^#$b: #"
  echo "$b: $(stat -c %s "$bin") bytes; NEEDED: $(readelf -d "$bin" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')"
  if readelf -d "$bin" | grep -Eiq 'NEEDED.*(mujoco|osmesa|libGL)'; then
    echo "cross: FAIL $b needs MuJoCo/OSMesa/GL" >&2
    exit 1
  fi
  "${QEMU[@]}" "$bin" --help | head -3 | sed "s#^#$b --help: #"
done

# --- end to end under qemu: the aarch64 emulator and the aarch64 deploy check on its pty --------
link="/tmp/autodig-cross-link.$$"
emu_out=$(mktemp)
"${QEMU[@]}" "$BUILD_DIR/bin/autodig-emulator" --link "$link" >"$emu_out" 2>&1 &
emu_pid=$!
trap 'kill "$emu_pid" 2>/dev/null || true; rm -f "$emu_out"' EXIT
for _ in $(seq 100); do grep -q '^link: ' "$emu_out" && break; sleep 0.1; done
pty=$(sed -n 's/^pty: //p' "$emu_out")
if [ -z "$pty" ]; then
  echo "cross: FAIL the emulator printed no pty:" >&2; cat "$emu_out" >&2; exit 1
fi
echo "cross: emulator (aarch64, qemu) on $pty"
rc=0
"${QEMU[@]}" "$BUILD_DIR/bin/autodig-deploy" check --port "$pty" | sed 's/^/  /' || rc=$?
kill -TERM "$emu_pid"
wait "$emu_pid" || true
trap - EXIT
sed 's/^/  emulator: /' "$emu_out" | tail -2
rm -f "$emu_out"
if [ "$rc" -ne 0 ]; then echo "cross: FAIL autodig-deploy check exited $rc" >&2; exit 1; fi
echo "cross: end-to-end check under qemu OK"

# --- the deploy-side suite under qemu -----------------------------------------------------------
if [ "$RUN_TESTS" = 1 ]; then
  # These tests start the tools as child processes (popen of /bin/sh, fork+exec). Under user-mode
  # qemu without binfmt_misc the kernel cannot exec an aarch64 child (ENOEXEC), so they cannot run
  # here; the end-to-end check above runs the same emulator + check pair under qemu instead.
  # They still run natively (scripts/test.sh) and on the Jetson.
  SKIP='^(Binaries|TrackerCommandsTest)\.'
  if [ -r /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then SKIP='^$'; fi
  echo "cross: ctest under qemu (skipped, they exec aarch64 children: $SKIP)"
  t0=$SECONDS
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 -E "$SKIP"
  echo "cross: ctest under qemu $((SECONDS - t0)) s"
fi
