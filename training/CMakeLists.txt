autodig_add_library(training
  SOURCES src/ppo_math.cc src/ppo_trainer.cc src/progress.cc
  DEPS autodig::policy autodig::core Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
# The learner's GEMMs dominate training time: always optimize them, even in Debug builds.
target_compile_options(autodig_training PRIVATE -O3)
