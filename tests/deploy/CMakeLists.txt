autodig_add_test(deploy_test
  SOURCES link_protocol_test.cc serial_port_test.cc stm32_firmware_test.cc stm32_machine_test.cc
          link_faults_test.cc
          binaries_test.cc
          tracker_commands_test.cc telemetry_contract_test.cc
  DEPS autodig::deploy autodig::mission autodig::planning autodig::policy
  LABELS deploy
  # Real-time runs on the emulator over a pty (seconds each; P01-P10 minutes when given).
  SLOW_TESTS TrackerCommandsTest.MoveTransportAndRawPointsAreCheckedForReach
             TrackerCommandsTest.TasksStartingAtANegativeSwingArePositioned
             TrackerCommandsTest.TrainedPolicyOnP01P10IfGiven
             LinkTest.StateMovesTheInternalWayInBothSchemas)
# The binaries and tracker-command tests run the tools as processes.
add_dependencies(deploy_test autodig-deploy autodig-emulator)
target_compile_definitions(deploy_test PRIVATE
  AUTODIG_DEPLOY_BIN="$<TARGET_FILE:autodig-deploy>"
  AUTODIG_EMULATOR_BIN="$<TARGET_FILE:autodig-emulator>")
