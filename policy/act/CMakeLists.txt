# ACT digging policy (libtorch): model, checkpoint, inference. Built only with AUTODIG_ACT, so the
# torch-free deploy build keeps working without it. Torch stays out of the public headers except
# act_net.h, which only the .cc files of this library and of the ACT trainer include.
if(NOT AUTODIG_ACT)
  return()
endif()
autodig_add_library(act
  SOURCES src/act_config.cc src/act_checkpoint.cc src/act_net.cc src/act_policy.cc
  DEPS autodig::core autodig::policy ${TORCH_LIBRARIES})
# Torch's CPU kernels are prebuilt; our own glue and the small loops still want optimization.
target_compile_options(autodig_act PRIVATE -O3)
