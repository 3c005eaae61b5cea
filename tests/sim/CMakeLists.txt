file(GLOB AUTODIG_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
autodig_add_test(sim_test SOURCES ${AUTODIG_SIM_TESTS} DEPS autodig::sim autodig::planning autodig::perception)
