# Stage logic on a kinematic test double of core::Machine (no MuJoCo).
autodig_add_test(mission_test SOURCES setpoint_routine_test.cc waypoint_follower_test.cc reference_dig_test.cc scheduler_test.cc
  motion_interface_test.cc
  DEPS autodig::mission)
# The same controllers on the real SimMachine digging the soil pile (needs the simulator).
if(TARGET autodig_sim)
  autodig_add_test(mission_sim_test SOURCES dig_cycle_sim_test.cc
    DEPS autodig::mission autodig::sim)
endif()
