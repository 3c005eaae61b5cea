autodig_add_test(policy_mlp_test SOURCES mlp_test.cc DEPS autodig::policy)
autodig_add_test(policy_checkpoint_test SOURCES checkpoint_test.cc DEPS autodig::policy)
autodig_add_test(policy_action_filter_test SOURCES action_filter_test.cc DEPS autodig::policy)
autodig_add_test(policy_tracker_obs_test SOURCES tracker_obs_test.cc DEPS autodig::policy)
