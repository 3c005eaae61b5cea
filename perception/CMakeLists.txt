# Point clouds -> elevation maps -> dig targets. Runs on real LiDAR clouds on the deployment
# host: no MuJoCo here.
autodig_add_library(perception
  SOURCES
    src/elevation_map.cc
    src/body_filter.cc
    src/target_selector.cc
    src/sequence.cc
    src/machine_bodies.cc
  DEPS autodig::core Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc)
