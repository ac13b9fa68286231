# evb_mission: the composition root. The Robot implementation over a robot I/O seam, the operator
# desk, the simulated operator, the environment and the run loop; the report of a trial.
add_library(evb_mission STATIC
  operator_mode.cpp
  seed_streams.cpp
  sim_robot_io.cpp
  operator_desk.cpp
  navigation_driver.cpp
  arm_executor.cpp
  arm_planners.cpp
  part_search.cpp
  grasp_task.cpp
  place_task.cpp
  detection_driver.cpp
  kmr_robot.cpp
  simulated_operator_agent.cpp
  environment.cpp
  simulated_trial.cpp
  trial_scoring.cpp
  mission_report.cpp
  groot_tree.cpp
  groot2_publisher.cpp
  tree_debugger.cpp
  run.cpp
)
evb_warnings(evb_mission)
target_include_directories(evb_mission PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_mission PUBLIC evb_skills evb_sim evb_perception evb_planning
                      PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog tinyxml2::tinyxml2
                              PkgConfig::ZMQ)
target_include_directories(evb_mission SYSTEM PRIVATE ${CPPZMQ_INCLUDE_DIR})
