if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/soil/CMakeLists.txt)
  add_subdirectory(soil)
endif()
file(GLOB AUTODIG_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
autodig_add_library(sim
  SOURCES ${AUTODIG_SIM_SOURCES}
  DEPS autodig::core mujoco::mujoco
  PRIVATE_DEPS PkgConfig::OSMESA ${OpenCV_LIBS} Threads::Threads)
if(TARGET autodig_soil)
  target_link_libraries(autodig_sim PUBLIC autodig::soil)
  target_compile_definitions(autodig_sim PUBLIC AUTODIG_HAVE_SOIL=1)
endif()
if(TARGET autodig_hydraulics)
  target_link_libraries(autodig_sim PUBLIC autodig::hydraulics)
endif()
