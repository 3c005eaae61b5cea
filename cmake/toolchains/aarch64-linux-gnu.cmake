# Cross-compiles autodig's deployment side (-DAUTODIG_SIM=OFF) for the Jetson: aarch64, Linux, glibc.
# Compilers: Debian's crossbuild-essential-arm64 (aarch64-linux-gnu-gcc/g++ 12).
#
# The aarch64 libraries (Eigen, urdfdom, yaml-cpp, NLopt, OpenCV, GTest) come from one of:
#   - a sysroot directory, Debian 12 arm64 packages extracted into it with the usual multiarch
#     layout (<sysroot>/usr/lib/aarch64-linux-gnu). scripts/cross-build-jetson.sh builds it at
#     /opt/autodig/sysroot-aarch64; -DAUTODIG_AARCH64_SYSROOT=<dir> (or the environment variable
#     of that name) points elsewhere. This is the default: Debian's libopencv-dev and
#     libyaml-cpp-dev are not Multi-Arch: same, so their :arm64 builds cannot be installed
#     beside the amd64 ones the native build uses.
#   - Debian multiarch on the build host itself (dpkg --add-architecture arm64 and the :arm64 -dev
#     packages in /usr/lib/aarch64-linux-gnu), for a host that only cross-builds:
#     -DAUTODIG_AARCH64_SYSROOT=multiarch.
# Tests and tools run under qemu-aarch64 (CMAKE_CROSSCOMPILING_EMULATOR), so ctest works.
# -DAUTODIG_AARCH64_CPU=<cpu> tunes for one board (cortex-a78ae: Orin; carmel: Xavier); the
# default is generic armv8-a, which runs on every Jetson.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# try_compile projects re-read this file without the cache: pass the two settings on.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES AUTODIG_AARCH64_SYSROOT AUTODIG_AARCH64_CPU)

if(NOT DEFINED AUTODIG_AARCH64_SYSROOT)
  if(DEFINED ENV{AUTODIG_AARCH64_SYSROOT})
    set(AUTODIG_AARCH64_SYSROOT "$ENV{AUTODIG_AARCH64_SYSROOT}")
  else()
    set(AUTODIG_AARCH64_SYSROOT /opt/autodig/sysroot-aarch64)
  endif()
endif()
set(AUTODIG_AARCH64_SYSROOT "${AUTODIG_AARCH64_SYSROOT}" CACHE STRING
    "aarch64 sysroot directory, or 'multiarch' for the host's /usr/lib/aarch64-linux-gnu")

if(AUTODIG_AARCH64_SYSROOT STREQUAL "multiarch")
  if(NOT EXISTS /usr/lib/aarch64-linux-gnu/libc.so.6 AND NOT EXISTS /lib/aarch64-linux-gnu/libc.so.6)
    message(FATAL_ERROR "AUTODIG_AARCH64_SYSROOT=multiarch: no libc.so.6 in "
                        "/usr/lib/aarch64-linux-gnu; expected libc6:arm64 and the :arm64 -dev "
                        "packages installed on this host")
  endif()
  # Libraries and CMake packages in /usr/lib/aarch64-linux-gnu, headers in /usr/include.
  set(CMAKE_FIND_ROOT_PATH /usr)
  set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
  set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
  set(_autodig_qemu_root /)
else()
  if(NOT IS_DIRECTORY "${AUTODIG_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu")
    message(FATAL_ERROR "AUTODIG_AARCH64_SYSROOT=${AUTODIG_AARCH64_SYSROOT}: expected a sysroot "
                        "directory holding usr/lib/aarch64-linux-gnu (run "
                        "scripts/cross-build-jetson.sh, or pass 'multiarch')")
  endif()
  set(CMAKE_SYSROOT "${AUTODIG_AARCH64_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH "${AUTODIG_AARCH64_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
  set(_autodig_qemu_root "${AUTODIG_AARCH64_SYSROOT}")
endif()
# Build tools (qemu, pkg-config, ...) are the host's.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)

# qemu-aarch64 -L <root>: the aarch64 loader and libraries come from the sysroot.
find_program(AUTODIG_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${AUTODIG_QEMU_AARCH64};-L;${_autodig_qemu_root}")

if(AUTODIG_AARCH64_CPU)
  set(CMAKE_C_FLAGS_INIT "-mcpu=${AUTODIG_AARCH64_CPU}")
  set(CMAKE_CXX_FLAGS_INIT "-mcpu=${AUTODIG_AARCH64_CPU}")
endif()

# -march=native would tune for the build host, not the Jetson.
set(AUTODIG_NATIVE OFF CACHE BOOL "Compile with -march=native (off for cross builds)" FORCE)
