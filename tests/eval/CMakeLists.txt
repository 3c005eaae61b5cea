autodig_add_test(eval_target_study_test SOURCES target_study_test.cc DEPS autodig::eval)
autodig_add_test(eval_payload_study_test SOURCES payload_study_test.cc DEPS autodig::eval)
autodig_add_test(eval_sim2real_test SOURCES sim2real_test.cc DEPS autodig::eval)
target_link_libraries(eval_sim2real_test PRIVATE opencv_imgcodecs)
