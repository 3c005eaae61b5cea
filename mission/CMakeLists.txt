# Mission-level controllers over core::Machine (DESIGN.md): Fixed Dig, Fixed Dump, the scripted
# reference dig and carry, one dig-carry-dump cycle, the RL Tracker as a stage, and the shared
# MotionInterface they all command through. No MuJoCo here: deployment links it.
autodig_add_library(mission
  SOURCES src/setpoint_routine.cc src/fixed_dig.cc src/waypoint_follower.cc src/reference_dig.cc
          src/dig_cycle.cc src/motion_interface.cc src/tracker_motion.cc src/scheduler.cc
  DEPS autodig::core autodig::hydraulics autodig::planning autodig::policy autodig::perception)
