autodig_add_test(deploy_test
  SOURCES link_protocol_test.cc serial_port_test.cc stm32_firmware_test.cc stm32_machine_test.cc
          binaries_test.cc
          tracker_commands_test.cc telemetry_contract_test.cc
  DEPS autodig::deploy autodig::planning autodig::policy
  LABELS deploy)
# The binaries and tracker-command tests run the tools as processes.
add_dependencies(deploy_test autodig-deploy autodig-emulator)
target_compile_definitions(deploy_test PRIVATE
  AUTODIG_DEPLOY_BIN="$<TARGET_FILE:autodig-deploy>"
  AUTODIG_EMULATOR_BIN="$<TARGET_FILE:autodig-emulator>")
