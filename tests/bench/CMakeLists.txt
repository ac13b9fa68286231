# evb_bench: the benchmark suites behind build/evbsort-bench. Each module adds its <module>_bench.cpp
# here. The shipped evbsort binary links nothing from tests/.
add_library(evb_bench STATIC
  suites.cpp
  bt_bench.cpp
  sensors_bench.cpp
  perception_bench.cpp
  self_init_bench.cpp
  arm_bench.cpp
  nav_bench.cpp
  nav_world_bench.cpp  # the real worlds, through the mission's robot
  sim_bench.cpp
  ../planning/nav_sim.cpp  # the 2D case A replica the nav suite drives
)
evb_warnings(evb_bench)
target_include_directories(evb_bench PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_bench PUBLIC evb_bt evb_sim evb_perception evb_planning evb_skills
                      evb_mission)

# evbsort-bench: runs the suites and prints the figures (--quick, --json, --only SUITE...).
add_executable(evbsort-bench main.cpp)
evb_warnings(evbsort-bench)
target_include_directories(evbsort-bench PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(evbsort-bench PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
target_link_libraries(evbsort-bench PRIVATE evb_bench CLI11::CLI11 spdlog::spdlog
                      nlohmann_json::nlohmann_json)
# The binary is expected at build/evbsort-bench, next to build/evbsort.
set_target_properties(evbsort-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
