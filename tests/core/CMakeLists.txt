autodig_add_test(core_test SOURCES kinematics_test.cc config_test.cc axes_test.cc DEPS autodig::core)
