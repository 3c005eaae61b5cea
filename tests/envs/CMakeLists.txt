autodig_add_test(envs_test SOURCES tracker_env_test.cc tracker_runner_test.cc DEPS autodig::envs autodig::planning)
