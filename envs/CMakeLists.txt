autodig_add_library(envs
  SOURCES src/tracker_env.cc
  DEPS autodig::sim autodig::mission autodig::policy autodig::planning autodig::hydraulics Threads::Threads)
# The ACT digging environment and its scripted demonstrator (joystick semantics).
target_sources(autodig_envs PRIVATE src/dig_env.cc src/dig_demonstrator.cc)
