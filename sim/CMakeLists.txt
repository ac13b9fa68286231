# evb_sim_types: the plain data of sim/types.h (poses, part classes, images, scans), which the
# tree's skills may use without the simulator.
add_library(evb_sim_types STATIC
  types.cpp
)
evb_warnings(evb_sim_types)
target_include_directories(evb_sim_types PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_sim_types PUBLIC Eigen3::Eigen)

# evb_sim: the Simbody world, robot model, scenarios and the simulated sensors.
add_library(evb_sim STATIC)
evb_warnings(evb_sim)
target_include_directories(evb_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_sim PUBLIC evb_sim_types Eigen3::Eigen)

# --- the world: scenario, catalogue and robot loading, the Simbody world, scoring.
# Simbody and urdfdom stay private (no public header includes them).
target_sources(evb_sim PRIVATE
  detail/json_reader.cpp
  detail/contact_model.cpp
  part_catalog.cpp
  robot_model.cpp
  scenario.cpp
  world.cpp
  detail/arm_motion.cpp
  detail/base_drive.cpp
  detail/contact_force.cpp
  detail/obstacle_set.cpp
  detail/part_dynamics.cpp
  detail/part_sleep.cpp
  detail/robot_links.cpp
  detail/scene_publisher.cpp
  detail/vacuum_gripper.cpp
  detail/world_model_builder.cpp
  scoring.cpp
  obstacle_scheduler.cpp
)
# Simbody 3.7's index types make operator== ambiguous under C++20's reversed candidates: the files
# that include Simbody.h (through detail/simbody_model.h) are compiled as C++17.
set_source_files_properties(detail/contact_force.cpp detail/part_dynamics.cpp
                            detail/world_model_builder.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
target_include_directories(evb_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(evb_sim PRIVATE SimTKsimbody SimTKmath SimTKcommon ${urdfdom_LIBRARIES}
                      nlohmann_json::nlohmann_json spdlog::spdlog)

# --- simulated sensors: Embree mirror, RGB-D camera, lasers, occupancy map, PNG/PGM IO.
# Embree and OpenCV stay private to evb_sim (no public header includes them).
target_sources(evb_sim PRIVATE
  embree_scene.cpp
  lighting.cpp
  rgbd_camera.cpp
  laser_scanner.cpp
  sensors.cpp
  occupancy_map_builder.cpp
  occupancy_map_io.cpp
  image_io.cpp
)
target_link_libraries(evb_sim PRIVATE embree opencv_core opencv_imgproc opencv_imgcodecs
                      spdlog::spdlog Threads::Threads)
