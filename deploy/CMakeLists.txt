# Deployment: STM32 link protocol, Stm32Machine, the hardware emulator and the two binaries.
# Never depends on sim, envs, training or MuJoCo (it builds with -DAUTODIG_SIM=OFF).
autodig_add_library(deploy
  SOURCES src/link_protocol.cc src/serial_port.cc src/stm32_emulator.cc src/stm32_firmware.cc
          src/stm32_machine.cc
  DEPS autodig::core autodig::hydraulics Threads::Threads)

add_executable(autodig-emulator tools/emulator_main.cc)
target_link_libraries(autodig-emulator PRIVATE autodig::deploy)
autodig_compile_options(autodig-emulator)

# The deployment binary runs the same mission code as the simulator (MotionInterface, the RL
# Tracker, the planner), never the simulator itself.
add_executable(autodig-deploy tools/deploy_main.cc tools/tracker_commands.cc tools/tool_util.cc)
target_link_libraries(autodig-deploy PRIVATE autodig::deploy autodig::mission autodig::planning
                                             autodig::policy)
autodig_compile_options(autodig-deploy)

# The deployment binary must not pull in the simulator: fail the build if it links anything of it.
foreach(_t autodig-deploy autodig-emulator autodig_deploy)
  get_target_property(_libs ${_t} LINK_LIBRARIES)
  foreach(_l IN LISTS _libs)
    if(_l MATCHES "(^|::|_)(sim|envs|training|eval|soil)$" OR _l MATCHES "mujoco|OSMesa|osmesa")
      message(FATAL_ERROR "deploy: ${_t} must not link ${_l} (DESIGN.md: never sim/MuJoCo)")
    endif()
  endforeach()
endforeach()
