# libFuzzer targets (AUTODIG_FUZZ=ON, clang): one per parser of outside input, each feeding the
# bytes to the same function the binaries call. scripts/fuzz.sh builds and runs them; the seed
# inputs are in corpus/<target>/ (regenerate the binary ones with fuzz_make_seeds).
#
# The libraries are the instrumented ones of this build (the top level's AUTODIG_FUZZ flags).
# Two parsers live in libraries that are too heavy to link here and are compiled in directly:
# the ACT checkpoint (policy/act: the format is torch-free, the library links libtorch) and the
# HDF5 episode reader (training: the reader is one file, the library is the PPO trainer).

find_package(HDF5 REQUIRED COMPONENTS CXX)

set(AUTODIG_FUZZ_TARGETS "")
# autodig_add_fuzzer(<name> [SOURCES ...] [DEPS ...] [INCLUDES ...]): fuzz/<name>.cc -> bin.
function(autodig_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;INCLUDES" ${ARGN})
  add_executable(${name} ${name}.cc ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${ARG_INCLUDES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  autodig_compile_options(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  set(AUTODIG_FUZZ_TARGETS ${AUTODIG_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

set(_src ${PROJECT_SOURCE_DIR})

# The machine link (deploy/link_protocol.h, stm32_firmware.h).
autodig_add_fuzzer(command_json_fuzz DEPS autodig::deploy)
autodig_add_fuzzer(telemetry_csv_fuzz DEPS autodig::deploy)

# YAML configs.
autodig_add_fuzzer(machine_yaml_fuzz DEPS autodig::hydraulics)
autodig_add_fuzzer(planner_yaml_fuzz DEPS autodig::planning)
autodig_add_fuzzer(tasks_yaml_fuzz DEPS autodig::planning)
if(TARGET autodig_soil)
  autodig_add_fuzzer(soil_yaml_fuzz DEPS autodig::soil)
endif()
# assets/training/act.yaml: apps/act_train_file.h (model + trainer config, header-only structs).
autodig_add_fuzzer(act_yaml_fuzz DEPS autodig::policy
  INCLUDES ${_src}/apps ${_src}/policy/act/include ${_src}/training/include)
# assets/training/tracker.yaml: apps/tracker_setup.h's TrackerTrainConfig (PPO + environment
# config, whose structs live in the simulator's headers: needs MuJoCo's headers, not its library).
if(AUTODIG_SIM)
  get_target_property(_mujoco_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  autodig_add_fuzzer(tracker_yaml_fuzz DEPS autodig::policy autodig::hydraulics
    INCLUDES ${_src}/apps ${_src}/envs/include ${_src}/sim/include ${_src}/sim/soil/include
             ${_src}/training/include ${_mujoco_inc})
endif()

# Binary formats.
autodig_add_fuzzer(tracker_checkpoint_fuzz DEPS autodig::policy)
autodig_add_fuzzer(act_checkpoint_fuzz DEPS autodig::policy
  SOURCES ${_src}/policy/act/src/act_checkpoint.cc ${_src}/policy/act/src/act_config.cc
  INCLUDES ${_src}/policy/act/include)
autodig_add_fuzzer(sequence_fuzz DEPS autodig::perception)
autodig_add_fuzzer(demo_hdf5_fuzz DEPS autodig::core ${HDF5_LIBRARIES}
  SOURCES ${_src}/training/src/demo_dataset.cc
  INCLUDES ${_src}/training/include ${HDF5_INCLUDE_DIRS})

# Logs.
autodig_add_fuzzer(ident_log_fuzz DEPS autodig::hydraulics)
autodig_add_fuzzer(machine_log_fuzz DEPS autodig::hydraulics)

# Writes the binary seed inputs with the project's own writers (not a fuzzer).
add_executable(fuzz_make_seeds make_seeds.cc ${_src}/training/src/demo_dataset.cc
                               ${_src}/policy/act/src/act_checkpoint.cc
                               ${_src}/policy/act/src/act_config.cc)
target_link_libraries(fuzz_make_seeds PRIVATE autodig::deploy autodig::policy autodig::perception
                                              autodig::hydraulics ${HDF5_LIBRARIES})
target_include_directories(fuzz_make_seeds PRIVATE ${_src}/training/include
                                                   ${_src}/policy/act/include ${HDF5_INCLUDE_DIRS})
autodig_compile_options(fuzz_make_seeds)
set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

add_custom_target(autodig_fuzzers DEPENDS ${AUTODIG_FUZZ_TARGETS})
# The list scripts/fuzz.sh runs.
file(WRITE ${CMAKE_BINARY_DIR}/fuzz/targets.txt "")
foreach(t IN LISTS AUTODIG_FUZZ_TARGETS)
  file(APPEND ${CMAKE_BINARY_DIR}/fuzz/targets.txt "${t}\n")
endforeach()
