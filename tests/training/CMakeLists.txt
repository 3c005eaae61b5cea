autodig_add_test(training_ppo_math_test SOURCES ppo_math_test.cc DEPS autodig::training)
autodig_add_test(training_ppo_trainer_test SOURCES ppo_trainer_test.cc
  DEPS autodig::training opencv_core opencv_imgcodecs)
