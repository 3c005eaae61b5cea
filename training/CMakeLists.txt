autodig_add_library(training
  SOURCES src/ppo_math.cc src/ppo_trainer.cc src/progress.cc
  DEPS autodig::policy autodig::core Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
# The learner's GEMMs dominate training time: always optimize them, even in Debug builds.
target_compile_options(autodig_training PRIVATE -O3)
# Demonstration datasets for ACT (HDF5, ACT's layout): demo_dataset.h, on libhdf5's C API.
# FindHDF5's C component try-compiles a .c file, and this project enables only CXX: the CXX
# component finds the same libhdf5 (and brings its C library along).
find_package(HDF5 REQUIRED COMPONENTS CXX)
target_sources(autodig_training PRIVATE src/demo_dataset.cc)
target_include_directories(autodig_training PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(autodig_training PRIVATE ${HDF5_LIBRARIES})
# ACT trainer (libtorch), its own target so that the PPO trainer's users do not pull in torch.
if(AUTODIG_ACT)
  autodig_add_library(act_training SOURCES src/act_trainer.cc
    DEPS autodig::act autodig::training autodig::core)
  target_compile_options(autodig_act_training PRIVATE -O3)
endif()
