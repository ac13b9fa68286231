# evb_bench: the benchmark suites behind `evbsort bench`. Each module adds its <module>_bench.cpp here.
add_library(evb_bench STATIC
  suites.cpp
  bt_bench.cpp
  sensors_bench.cpp
  perception_bench.cpp
  arm_bench.cpp
  nav_bench.cpp
  nav_world_bench.cpp  # the real worlds, through the robot facade
  sim_bench.cpp
  ../planning/nav_sim.cpp  # the 2D case A replica the nav suite drives
)
evb_warnings(evb_bench)
target_include_directories(evb_bench PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_bench PUBLIC evb_bt evb_sim evb_perception evb_planning evb_skills)
