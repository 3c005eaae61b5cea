# The paper's evaluation protocols as code. Add further protocol sources to this list.
set(AUTODIG_EVAL_SOURCES
  src/target_study.cc
  src/payload_study.cc
  src/sim2real.cc
)
autodig_add_library(eval
  SOURCES ${AUTODIG_EVAL_SOURCES}
  DEPS autodig::perception autodig::core
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
