# Mission-level controllers over core::Machine (DESIGN.md): Fixed Dig, Fixed Dump, the scripted
# reference dig and carry, and one dig-carry-dump cycle. No MuJoCo here: deployment links it.
autodig_add_library(mission
  SOURCES src/setpoint_routine.cc src/fixed_dig.cc src/waypoint_follower.cc src/reference_dig.cc
          src/dig_cycle.cc
  DEPS autodig::core autodig::hydraulics autodig::planning)
