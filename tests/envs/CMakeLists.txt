autodig_add_test(envs_test SOURCES tracker_env_test.cc tracker_runner_test.cc DEPS autodig::envs autodig::planning)
# The ACT digging environment and its scripted demonstrator.
autodig_add_test(envs_dig_test SOURCES dig_env_test.cc DEPS autodig::envs)
