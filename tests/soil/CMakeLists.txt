autodig_add_test(soil_test
  SOURCES fee_test.cc capacity_test.cc terrain_test.cc soil_model_test.cc
  DEPS autodig::soil)
# Own executable: it replaces global operator new to count allocations inside Step().
autodig_add_test(soil_alloc_test SOURCES alloc_test.cc DEPS autodig::soil)
