autodig_add_test(act_policy_test SOURCES act_policy_test.cc DEPS autodig::act)
# The trainer lives in training/, built with the simulator (AUTODIG_SIM).
if(TARGET autodig_act_training)
  autodig_add_test(act_trainer_test SOURCES act_trainer_test.cc DEPS autodig::act_training)
endif()
