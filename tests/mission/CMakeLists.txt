evb_add_test_suite(evb_mission_tests unit
  SOURCES mission_report_test.cpp
  LIBS evb_mission nlohmann_json::nlohmann_json)

# The mission's pieces on a scripted robot I/O (tests/support/fake_robot_io.h): no World, no
# Sensors. The operator desk uses the real tracker on a flat synthetic frame.
evb_add_test_suite(evb_mission_pieces_tests unit
  SOURCES arm_executor_test.cpp
          navigation_driver_test.cpp
          kmr_robot_test.cpp
          operator_desk_test.cpp
          release_spots_test.cpp
          seed_streams_test.cpp
          part_ledger_test.cpp
          tree_debugger_test.cpp
  LIBS evb_mission)

# Groot2 live monitoring: the publisher on a small tree of built-in nodes, asked by a ZeroMQ
# client of the test's own.
evb_add_test_suite(evb_groot2_publisher_tests unit
  SOURCES groot2_publisher_test.cpp
  LIBS evb_mission tinyxml2::tinyxml2 nlohmann_json::nlohmann_json PkgConfig::ZMQ)
target_include_directories(evb_groot2_publisher_tests SYSTEM PRIVATE ${CPPZMQ_INCLUDE_DIR})
