# evb_planning: navigation and arm planning, one source block each.
# The module's exception type is PlanningError (planning/planning_error.h).
add_library(evb_planning STATIC)

# Arm planning (kinematics, FCL collision model, OMPL planner, timing, grasp/place).
target_sources(evb_planning PRIVATE
  arm_types.cpp
  kinematics.cpp
  collision_primitives.cpp
  collision_model.cpp
  arm_planner.cpp
  part_geometry.cpp
  trajectory_timing.cpp
  grasp_planner.cpp
  place_planner.cpp
  cell_poses.cpp
)

# Navigation (occupancy map, costmap, A*, elastic band, path tracker, AMCL, navigator).
target_sources(evb_planning PRIVATE
  nav_types.cpp
  occupancy_map.cpp
  costmap.cpp
  astar.cpp
  elastic_band.cpp
  path_tracker.cpp
  amcl.cpp
  navigator.cpp
)
# Navigation uses OpenCV's exact distance transform (costmap inflation, AMCL likelihood field).
target_link_libraries(evb_planning PRIVATE opencv_imgproc opencv_core)

evb_warnings(evb_planning)
target_include_directories(evb_planning PUBLIC ${CMAKE_SOURCE_DIR})
# OMPL and FCL stay private: no public header of planning/ includes them.
target_include_directories(evb_planning SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(evb_planning
  PUBLIC evb_sim Eigen3::Eigen
  PRIVATE ${OMPL_LIBRARIES} fcl ${urdfdom_LIBRARIES} nlohmann_json::nlohmann_json spdlog::spdlog)
