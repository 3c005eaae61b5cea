autodig_add_test(hydraulics_test
  SOURCES linkage_test.cc actuator_test.cc controller_test.cc machine_params_test.cc
          identify_test.cc
  DEPS autodig::hydraulics)

# The machine's own logs; the real sweeps come from the shared data folder beside the checkout
# (tests that need them skip when it is absent).
set(AUTODIG_REAL_MACHINE_DATA "${CMAKE_SOURCE_DIR}/../shared/data/real-machine" CACHE PATH
    "Folder of the real machine's logs (boom.csv, arm.csv, bucket.csv)")
autodig_add_test(hydraulics_machine_log_test SOURCES machine_log_test.cc identify_real_test.cc
  DEPS autodig::hydraulics)
target_compile_definitions(hydraulics_machine_log_test
  PRIVATE AUTODIG_REAL_MACHINE_DATA="${AUTODIG_REAL_MACHINE_DATA}")
