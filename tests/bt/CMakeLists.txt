evb_add_test_suite(evb_bt_tests unit
  SOURCES controls_test.cpp decorators_test.cpp leaves_test.cpp script_test.cpp ports_test.cpp
          xml_test.cpp observer_test.cpp run_test.cpp compat_test.cpp
  LIBS evb_bt)
# Separate binary: it replaces the global operator new to count allocations.
evb_add_test_suite(evb_bt_alloc_tests unit
  SOURCES no_alloc_test.cpp
  LIBS evb_bt)
# The shipped CollectClass subtree with the real skill nodes on a scripted robot.
evb_add_test_suite(evb_skills_tree_tests unit
  SOURCES collect_class_tree_test.cpp
  LIBS evb_skills)
