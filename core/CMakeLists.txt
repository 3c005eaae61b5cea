autodig_add_library(core
  SOURCES src/files.cc src/kinematics.cc
  DEPS Eigen3::Eigen yaml-cpp
  PRIVATE_DEPS urdfdom::urdfdom_model)
