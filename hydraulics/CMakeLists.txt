autodig_add_library(hydraulics
  SOURCES src/linkage.cc src/actuator.cc src/controller.cc src/machine_params.cc src/identify.cc
          src/machine_log.cc src/calibration.cc
  DEPS autodig::core
  PRIVATE_DEPS NLopt::nlopt)
