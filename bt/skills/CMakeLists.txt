# evb_skills: the robot's behaviour-tree nodes on the narrow Robot facade. They see only the tree
# engine and sim/types.h (plain poses and part classes), never the simulator.
add_library(evb_skills STATIC
  skills.cpp
)
evb_warnings(evb_skills)
target_include_directories(evb_skills PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_skills PUBLIC evb_bt evb_sim_types PRIVATE spdlog::spdlog)
