autodig_add_test(training_ppo_math_test SOURCES ppo_math_test.cc DEPS autodig::training)
autodig_add_test(training_ppo_trainer_test SOURCES ppo_trainer_test.cc
  DEPS autodig::training opencv_core opencv_imgcodecs)
# Demonstration datasets (HDF5): the test damages files through libhdf5 itself.
find_package(HDF5 REQUIRED COMPONENTS CXX)
autodig_add_test(training_demo_dataset_test SOURCES demo_dataset_test.cc DEPS autodig::training)
target_include_directories(training_demo_dataset_test PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(training_demo_dataset_test PRIVATE ${HDF5_LIBRARIES})
# The same files read by python3-h5py as ACT's reference loader reads them (skips without h5py).
autodig_add_test(training_demo_dataset_h5py_test SOURCES demo_dataset_h5py_test.cc
  DEPS autodig::training)
target_compile_definitions(training_demo_dataset_h5py_test PRIVATE
  AUTODIG_ACT_READER_PY="${CMAKE_CURRENT_SOURCE_DIR}/act_reference_read.py")
