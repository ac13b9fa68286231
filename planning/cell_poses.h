// The base poses and the viewing configuration a workstation needs, computed from its geometry and
// the robot instead of written by hand: view points whose camera footprints cover the tray floor,
// the LookAtTable configuration, candidate base poses beside each long side of the table from which
// the arm reaches the tray, and a place pose beside each bin. What a scenario gives by hand wins.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/part_catalog.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"

namespace evb::planning {

/// The choices behind the computed poses (defaults: the shipped KMR iiwa's workstation).
struct CellPosesOptions {
  double side_clearance_m = 0.10;     // between the base footprint and the table or a bin
  double candidate_spacing_m = 0.25;  // shoulder to shoulder along a long side
  double camera_height_m = 0.84;      // the camera above the tray floor at LookAtTable
  double view_overlap_m = 0.36;       // shared by neighbouring view points along the table
  double view_edge_margin_m = 0.10;   // the end images reach this far past the short walls
  double camera_tilt_rad = 0.026;     // towards the table's centre line (1.5 deg)
  double max_grasp_reach_m = 0.80;    // shoulder to grasp point, horizontally
  double max_place_reach_m = 0.85;    // shoulder to bin centre, horizontally
};

/// The floor area one view point sees: an axis-aligned rectangle of the tray floor plane in W.
struct ViewFootprint {
  std::string view_point;
  Eigen::Vector2d min_W = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_W = Eigen::Vector2d::Zero();
  bool contains(const Eigen::Vector2d& p_W, double margin_m = 0.0) const {
    return (p_W.array() >= min_W.array() + margin_m).all() &&
           (p_W.array() <= max_W.array() - margin_m).all();
  }
};

/// What completeCellPoses computed (everything else the scenario gave).
struct CellPosesSummary {
  bool view_points = false;
  bool look_at_table = false;
  bool candidate_base_poses = false;
  std::vector<std::string> place_poses;  // ids of the bins whose place pose was computed
  double wall_time_s = 0.0;
};

/// Fills in what the scenario leaves out: `view_points`, `look_at_table_rad`,
/// `candidate_base_poses` and each bin's place pose (`place_pose_id` empty). Deterministic.
/// Throws sim::ScenarioError naming the field, the bin or the part when nothing works: no
/// collision-free viewing configuration, a tray the camera cannot cover from its long sides, a bin
/// with no free side to stand at or out of the arm's reach; with computed view points, a part no
/// image shows whole; with computed candidates, a part beyond the arm's reach from all of them.
CellPosesSummary completeCellPoses(sim::Scenario& scenario, const sim::RobotModel& robot,
                                   const CellPosesOptions& options = {});

/// The tray floor each view point of a complete scenario sees at its LookAtTable configuration.
std::vector<ViewFootprint> viewFootprints(const sim::Scenario& scenario,
                                          const sim::RobotModel& robot);

/// Checks every part of a complete scenario against the robot, as a run needs them: whole inside
/// some view point's image (each corner of its bounding box 8 px inside), and graspable (IK and
/// collision-free, the arm at LookAtTable) from some candidate base pose. Throws sim::ScenarioError
/// at
/// "/parts/<i>/pose" naming the part and what it lacks.
void checkPartsReachable(const sim::Scenario& scenario, const sim::RobotModel& robot,
                         const sim::PartCatalog& catalog);

/// Loads a scenario file and completes its poses: what a run uses. `assets_dir` as loadScenario.
sim::Scenario loadCompleteScenario(const std::string& path, const std::string& assets_dir,
                                   CellPosesSummary* summary = nullptr);

}  // namespace evb::planning
