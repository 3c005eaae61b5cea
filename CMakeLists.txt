cmake_minimum_required(VERSION 3.25)
project(autodig VERSION 0.1.0 LANGUAGES CXX)

option(AUTODIG_SIM "Build the MuJoCo simulator, environments, trainer and evaluation" ON)
option(AUTODIG_BUILD_TESTS "Build the GoogleTest suites" ON)
option(AUTODIG_NATIVE "Compile with -march=native (off for cross builds)" ON)
# The same numbers on every x86-64 machine: a fixed ISA level (x86-64-v2: SSE4.2, no AVX/FMA)
# instead of -march=native, and no floating-point contraction (a*b+c stays two roundings), so
# Eigen's kernels and our code take the same paths everywhere. Overrides AUTODIG_NATIVE.
option(AUTODIG_REPRODUCIBLE "Fixed ISA (x86-64-v2) and -ffp-contract=off instead of -march=native" OFF)
# The ISA level of a reproducible build: x86-64-v2 runs on every x86-64 machine of the last 15
# years; x86-64-v3 (AVX2 + FMA as Eigen's explicit intrinsics, Haswell / Zen and later). `bench
# train` on the 2-core dev machine: -march=native 13.9-16.6k steps/s end to end, v3 13.2-14.9k,
# v2 6.6k (its learner 3x slower).
set(AUTODIG_REPRODUCIBLE_ISA "x86-64-v2" CACHE STRING "-march= level of AUTODIG_REPRODUCIBLE")
option(AUTODIG_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; instruments every library)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Fuzzing (fuzz/, scripts/fuzz.sh): every library is instrumented for libFuzzer's coverage and
# for ASan + UBSan (UB aborts, so libFuzzer sees it as a crash); only the fuzz targets link the
# fuzzer's main.
if(AUTODIG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AUTODIG_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AutodigHelpers)

# Dependencies of the deployment path (always).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(NLopt REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Threads REQUIRED)

if(AUTODIG_SIM)
  find_package(mujoco REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
endif()

# libtorch (ACT policy, model and trainer): required with the simulator, optional for deploy.
if(AUTODIG_SIM)
  find_package(Torch REQUIRED)
else()
  find_package(Torch QUIET)
endif()
option(AUTODIG_ACT "Build the ACT digging policy (libtorch)" ${Torch_FOUND})
if(AUTODIG_ACT AND NOT Torch_FOUND)
  message(FATAL_ERROR "AUTODIG_ACT is ON but libtorch was not found (install libtorch-dev)")
endif()

# Developer aid: folders to leave out of this build tree (e.g. one that is mid-edit).
set(AUTODIG_SKIP_DIRS "" CACHE STRING "Library folders to skip (semicolon list)")

set(AUTODIG_ASSETS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/assets)

# Libraries in dependency order (DESIGN.md). A folder that does not exist yet is skipped.
set(AUTODIG_DEPLOY_LIBS core hydraulics perception planning policy mission)
set(AUTODIG_SIM_LIBS sim envs training eval)
foreach(lib IN LISTS AUTODIG_DEPLOY_LIBS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt AND NOT lib IN_LIST AUTODIG_SKIP_DIRS)
    add_subdirectory(${lib})
  endif()
endforeach()
if(AUTODIG_SIM)
  foreach(lib IN LISTS AUTODIG_SIM_LIBS)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt AND NOT lib IN_LIST AUTODIG_SKIP_DIRS)
      add_subdirectory(${lib})
    endif()
  endforeach()
endif()
foreach(dir deploy apps bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt AND NOT dir IN_LIST AUTODIG_SKIP_DIRS)
    add_subdirectory(${dir})
  endif()
endforeach()

if(AUTODIG_FUZZ)
  add_subdirectory(fuzz)
endif()

if(AUTODIG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
