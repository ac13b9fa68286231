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
