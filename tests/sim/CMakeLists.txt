evb_add_test_suite(evb_sim_tests unit
  SOURCES types_test.cpp
  LIBS evb_sim)
