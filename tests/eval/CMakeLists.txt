autodig_add_test(eval_target_study_test SOURCES target_study_test.cc DEPS autodig::eval)
autodig_add_test(eval_payload_study_test SOURCES payload_study_test.cc DEPS autodig::eval)
