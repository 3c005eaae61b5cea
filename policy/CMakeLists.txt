autodig_add_library(policy SOURCES src/mlp.cc src/checkpoint.cc src/tracker.cc DEPS autodig::core)
