evb_add_test_suite(evb_e2e_tests e2e
  TIMEOUT 600
  SOURCES mini_run_test.cpp
  LIBS evb_mission)

evb_add_test_suite(evb_nav_world_tests e2e
  TIMEOUT 600
  SOURCES nav_world_test.cpp
  LIBS evb_skills evb_sim)
