evb_add_test_suite(evb_perception_tests unit
  SOURCES tracker_test.cpp object_model_test.cpp simulated_operator_test.cpp tray_map_test.cpp
          self_initializer_test.cpp
  LIBS evb_perception nlohmann_json::nlohmann_json ${OpenCV_LIBS})

# The perception benchmark alone (also registered in evb_bench for evbsort-bench); not a test.
add_executable(evb_perception_bench perception_bench_main.cpp ../bench/perception_bench.cpp
               ../bench/self_init_bench.cpp)
evb_warnings(evb_perception_bench)
target_include_directories(evb_perception_bench PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(evb_perception_bench PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
target_link_libraries(evb_perception_bench PRIVATE evb_perception nlohmann_json::nlohmann_json)
