autodig_add_test(hydraulics_test
  SOURCES linkage_test.cc actuator_test.cc controller_test.cc machine_params_test.cc
          identify_test.cc
  DEPS autodig::hydraulics)
