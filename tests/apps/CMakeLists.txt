# End-to-end tests of the `autodig` binary: each test runs it as a separate process in a
# temporary folder. AUTODIG_CLI is the binary under test; building a test builds it first.
autodig_add_test(apps_cli_test SOURCES cli_test.cc DEPS autodig::hydraulics
  SLOW_TESTS CliTest.HelpListsTheSubcommandsAndEachHelpExitsZero CliPlanTest.BadInputIsAClearError
             CliSimTest.MalformedScheduleNamesFileAndLine)
target_compile_definitions(apps_cli_test PRIVATE AUTODIG_CLI="$<TARGET_FILE:autodig>")
add_dependencies(apps_cli_test autodig)

# Table IV (`eval mission`) and the payload figure (`eval payload --png`) end to end.
autodig_add_test(apps_mission_study_test SOURCES mission_study_cli_test.cc DEPS autodig::core
  SLOW_TESTS CliEvalMissionTest.OneReferenceScoopEndToEnd CliEvalPayloadTest.PngFigureOfBothMethods)
target_compile_definitions(apps_mission_study_test PRIVATE AUTODIG_CLI="$<TARGET_FILE:autodig>")
add_dependencies(apps_mission_study_test autodig)

# Training, resume and evaluation: tiny runs (about 8 s in all on 2 cores).
autodig_add_test(apps_train_eval_test SOURCES train_eval_test.cc DEPS autodig::core LABELS slow)
target_compile_definitions(apps_train_eval_test PRIVATE AUTODIG_CLI="$<TARGET_FILE:autodig>")
add_dependencies(apps_train_eval_test autodig)

# ACT demonstrations: record two episodes, resume (reads the files through training's reader).
autodig_add_test(apps_record_demos_test SOURCES record_demos_test.cc DEPS autodig::training
  SLOW_TESTS CliRecordDemosTest.RecordsTwoEpisodesAndResumes)
target_compile_definitions(apps_record_demos_test PRIVATE AUTODIG_CLI="$<TARGET_FILE:autodig>")
add_dependencies(apps_record_demos_test autodig)

# ACT commands end to end (record, train, resume, evaluate, dig in the mission); needs libtorch.
if(TARGET autodig_act_training)
  autodig_add_test(apps_act_test SOURCES act_cli_test.cc DEPS autodig::core LABELS slow)
  target_compile_definitions(apps_act_test PRIVATE AUTODIG_CLI="$<TARGET_FILE:autodig>")
  add_dependencies(apps_act_test autodig)
endif()

# Replays of the real machine's sweeps (sim --replay, identify --log): assets/data/real-machine
# (the tests skip where it is absent).
set(AUTODIG_REAL_MACHINE_DATA "${CMAKE_SOURCE_DIR}/assets/data/real-machine")
autodig_add_test(apps_replay_test SOURCES replay_test.cc DEPS autodig::hydraulics)
target_compile_definitions(apps_replay_test PRIVATE AUTODIG_CLI="$<TARGET_FILE:autodig>"
  AUTODIG_REAL_MACHINE_DATA="${AUTODIG_REAL_MACHINE_DATA}")
add_dependencies(apps_replay_test autodig)

# Every shipped YAML under assets/ against its config struct's defaults (no binary needed).
set(_shipped_config_deps autodig::eval autodig::envs autodig::training autodig::planning
    autodig::perception autodig::soil autodig::hydraulics autodig_cli)
if(TARGET autodig_act_training)
  list(APPEND _shipped_config_deps autodig::act_training)
endif()
autodig_add_test(apps_shipped_config_test SOURCES shipped_config_test.cc
  DEPS ${_shipped_config_deps})
if(TARGET autodig_act_training)
  target_compile_definitions(apps_shipped_config_test PRIVATE AUTODIG_HAS_ACT=1)
endif()
