autodig_add_library(envs
  SOURCES src/tracker_env.cc
  DEPS autodig::sim autodig::mission autodig::policy autodig::planning autodig::hydraulics Threads::Threads)
