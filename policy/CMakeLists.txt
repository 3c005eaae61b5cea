autodig_add_library(policy SOURCES src/mlp.cc src/checkpoint.cc src/tracker.cc src/tracker_runner.cc DEPS autodig::core)
add_subdirectory(act)
