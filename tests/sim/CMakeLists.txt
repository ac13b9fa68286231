evb_add_test_suite(evb_sim_tests unit
  SOURCES types_test.cpp
  LIBS evb_sim)

# --- simulated sensors
evb_add_test_suite(evb_sensors_tests unit
  SOURCES camera_render_test.cpp laser_scan_test.cpp occupancy_map_test.cpp
          occupancy_map_io_test.cpp sensors_image_io_test.cpp sensors_mirror_test.cpp
          camera_shading_test.cpp
  LIBS evb_sim embree)

# --- the world
evb_add_test_suite(evb_sim_world_tests unit
  SOURCES world_test.cpp scenario_test.cpp robot_model_test.cpp contact_model_test.cpp
          obstacle_scheduler_test.cpp scenario_lighting_test.cpp
  LIBS evb_sim nlohmann_json::nlohmann_json)
