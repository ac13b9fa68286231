evb_add_test_suite(evb_mission_tests unit
  SOURCES mission_report_test.cpp
  LIBS evb_mission nlohmann_json::nlohmann_json)
