evb_add_test_suite(evb_e2e_tests e2e
  TIMEOUT 600
  SOURCES mini_run_test.cpp
  LIBS evb_mission)

# The real world (Simbody, Embree, the arm planners) without the tree: navigation routes, the
# scenarios' reachability, grasps, the search for parts.
evb_add_test_suite(evb_world_robot_tests e2e
  TIMEOUT 600
  SOURCES nav_world_test.cpp scenario_reach_test.cpp grasp_world_test.cpp search_world_test.cpp
  LIBS evb_mission evb_sim)

# A generated layout (server/cli's generator) with computed poses, run to the end.
if(TARGET evb_scenario_gen)
  evb_add_test_suite(evb_generated_run_tests e2e
    TIMEOUT 900
    SOURCES generated_layout_run_test.cpp
    LIBS evb_mission evb_scenario_gen)
endif()

# Parallel trials: `evbsort run --jobs 2` records what `--jobs 1` records for the same seeds.
if(TARGET evbsort)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME run_jobs_gives_the_same_report
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/jobs_report_test.py
                   $<TARGET_FILE:evbsort>
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(run_jobs_gives_the_same_report PROPERTIES LABELS e2e TIMEOUT 400
    PASS_REGULAR_EXPRESSION "gives the same report and store")
endif()
