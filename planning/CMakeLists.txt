autodig_add_library(planning
  SOURCES
    src/config.cc
    src/waypoints.cc
    src/ik.cc
    src/plan.cc
    src/task_file.cc
    src/dls.cc
    src/hydraulics_glue.cc
  DEPS autodig::core autodig::hydraulics Eigen3::Eigen
  PRIVATE_DEPS NLopt::nlopt yaml-cpp)
