# evb_sim: the Simbody world, robot model, scenarios and the simulated sensors.
add_library(evb_sim STATIC
  types.cpp
)
evb_warnings(evb_sim)
target_include_directories(evb_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_sim PUBLIC Eigen3::Eigen)

# --- simulated sensors (issue 5): Embree mirror, RGB-D camera, lasers, occupancy map, PNG/PGM IO.
# Embree and OpenCV stay private to evb_sim (no public header includes them).
target_sources(evb_sim PRIVATE
  embree_scene.cpp
  rgbd_camera.cpp
  laser_scanner.cpp
  sensors.cpp
  occupancy_map_builder.cpp
  occupancy_map_io.cpp
  image_io.cpp
)
target_link_libraries(evb_sim PRIVATE embree opencv_core opencv_imgproc opencv_imgcodecs
                      spdlog::spdlog Threads::Threads)
