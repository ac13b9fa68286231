# Planning suites: the arm tests, then the navigation tests.
evb_add_test_suite(evb_planning_arm_tests unit
  SOURCES
    kinematics_test.cpp
    arm_collision_test.cpp
    arm_planner_test.cpp
    arm_timing_test.cpp
    arm_grasp_test.cpp
    fast_collision_test.cpp
    cell_poses_test.cpp
  LIBS evb_planning nlohmann_json::nlohmann_json)

# Navigation: costmap, A*, elastic band, AMCL and the navigator on a test-only 2D workstation
# (tests/planning/nav_sim.*: rasterised map, analytic laser ray-caster, kinematic base).
evb_add_test_suite(evb_nav_tests unit
  SOURCES
    nav_sim.cpp
    costmap_test.cpp
    astar_test.cpp
    nav_navigator_test.cpp
    eband_test.cpp
    amcl_test.cpp
    path_tracker_test.cpp
  LIBS evb_planning)
