# evb_skills: the robot's behaviour-tree nodes on the Robot facade, and SimRobot, the facade over
# the simulated robot (sim + perception + planning).
add_library(evb_skills STATIC
  skills.cpp
  sim_robot.cpp
)
evb_warnings(evb_skills)
target_include_directories(evb_skills PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_skills PUBLIC evb_bt evb_sim evb_perception evb_planning
                      PRIVATE spdlog::spdlog)
