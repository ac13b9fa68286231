# evb_sim: the Simbody world, robot model, scenarios and the simulated sensors.
add_library(evb_sim STATIC
  types.cpp
)
evb_warnings(evb_sim)
target_include_directories(evb_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_sim PUBLIC Eigen3::Eigen)
