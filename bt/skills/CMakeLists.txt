# evb_skills: the robot's behaviour-tree nodes on the Robot facade.
add_library(evb_skills INTERFACE)
target_include_directories(evb_skills INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_skills INTERFACE evb_bt evb_sim evb_perception evb_planning)
