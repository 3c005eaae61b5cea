# The paper's evaluation protocols as code. Add further protocol sources to this list.
set(AUTODIG_EVAL_SOURCES
  src/target_study.cc
  src/payload_study.cc
  src/sim2real.cc
  src/tracker_protocols.cc
  src/mission_study.cc
)
autodig_add_library(eval
  SOURCES ${AUTODIG_EVAL_SOURCES}
  DEPS autodig::mission autodig::perception autodig::core autodig::envs autodig::planning autodig::policy
       autodig::sim
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
