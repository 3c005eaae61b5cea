autodig_add_test(hydraulics_test
  SOURCES linkage_test.cc actuator_test.cc controller_test.cc machine_params_test.cc
          identify_test.cc
  DEPS autodig::hydraulics)

# The machine's own logs: the real single-axis sweeps (boom.csv, arm.csv, bucket.csv), copied
# into assets/data/real-machine from the controller firmware's public repository.
set(AUTODIG_REAL_MACHINE_DATA "${CMAKE_SOURCE_DIR}/assets/data/real-machine")
autodig_add_test(hydraulics_machine_log_test SOURCES machine_log_test.cc identify_real_test.cc
  calibration_test.cc
  DEPS autodig::hydraulics)
target_compile_definitions(hydraulics_machine_log_test
  PRIVATE AUTODIG_REAL_MACHINE_DATA="${AUTODIG_REAL_MACHINE_DATA}")
