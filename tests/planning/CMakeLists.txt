# Planning suites. Arm tests (one block) and navigation tests (another block): append to yours.
evb_add_test_suite(evb_planning_arm_tests unit
  SOURCES
    kinematics_test.cpp
  LIBS evb_planning)
