# autodig_add_library(<name> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# Creates the static library autodig_<name>, aliased autodig::<name>, with public headers in
# <folder>/include. Hot numerical code is optimized even in Debug builds.
function(autodig_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(autodig_${name} STATIC ${ARG_SOURCES})
  add_library(autodig::${name} ALIAS autodig_${name})
  target_include_directories(autodig_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(autodig_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  autodig_compile_options(autodig_${name})
endfunction()

function(autodig_compile_options target)
  # -Wmaybe-uninitialized: GCC 12 false positives inside Eigen's AVX-512 paths (hundreds of lines).
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized)
  if(AUTODIG_REPRODUCIBLE)
    target_compile_options(${target} PRIVATE -march=${AUTODIG_REPRODUCIBLE_ISA} -mtune=generic
      -ffp-contract=off)
  elseif(AUTODIG_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  target_compile_definitions(${target} PRIVATE AUTODIG_ASSETS_DIR="${AUTODIG_ASSETS_DIR}")
endfunction()

# autodig_add_test(<name> SOURCES ... DEPS ... [LABELS ...] [SLOW_TESTS Suite.Name ...])
# SLOW_TESTS: GoogleTest names (exact) that also get the ctest label `slow`, skipped by
# `AUTODIG_TEST_FAST=1 scripts/test.sh` (`ctest -LE slow`); the binary's other tests keep LABELS
# only. A whole binary is made slow with LABELS slow.
function(autodig_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS;SLOW_TESTS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  autodig_compile_options(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(ARG_LABELS)
    gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} DISCOVERY_TIMEOUT 60)
  endif()
  if(ARG_SLOW_TESTS)
    # Included by ctest after the discovered tests (gtest_discover_tests' PROPERTIES cannot
    # carry a list of labels through its post-build step).
    set(_labels ${ARG_LABELS} slow)
    set(_names "")
    foreach(t IN LISTS ARG_SLOW_TESTS)
      string(APPEND _names " [==[${t}]==]")
    endforeach()
    set(_script "${CMAKE_CURRENT_BINARY_DIR}/${name}_slow_labels.cmake")
    file(WRITE "${_script}" "set_tests_properties(${_names} PROPERTIES LABELS \"${_labels}\")\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_script}")
  endif()
endfunction()
