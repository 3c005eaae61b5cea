autodig_add_test(perception_elevation_map_test SOURCES elevation_map_test.cc
  DEPS autodig::perception)
autodig_add_test(perception_body_filter_test SOURCES body_filter_test.cc
  DEPS autodig::perception)
autodig_add_test(perception_target_selector_test SOURCES target_selector_test.cc
  DEPS autodig::perception)
autodig_add_test(perception_sequence_test SOURCES sequence_test.cc
  DEPS autodig::perception)
