autodig_add_test(planning_test
  SOURCES waypoints_test.cc ik_test.cc dls_test.cc task_file_test.cc
  DEPS autodig::planning autodig::hydraulics)
# Regenerates assets/tasks/p01_p10.yaml (a tool, not a test):
#   build/bin/planning_make_reference_tasks [out.yaml]
add_executable(planning_make_reference_tasks make_reference_tasks.cc)
target_link_libraries(planning_make_reference_tasks PRIVATE autodig::planning)
autodig_compile_options(planning_make_reference_tasks)
