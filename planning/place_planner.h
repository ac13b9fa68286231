// Placing a held part into its class's bin: a release pose low inside the bin (the part level and
// aligned with the bin), reached by an orientation-constrained motion so the part never flips.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "planning/grasp_planner.h"

namespace evb::planning {

/// A place problem: the bin (pose of its footprint centre on the floor, yaw about z; outer size)
/// and the held part (geometry, where it sits on the cup, its scene body).
struct PlaceRequest {
  Eigen::Isometry3d X_W_bin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d bin_size_m = Eigen::Vector3d(0.6, 0.4, 0.5);
  PartGeometry part;
  Eigen::Isometry3d X_EO = Eigen::Isometry3d::Identity();
  int part_body_id = -1;
  ArmConfig q_start = ArmConfig::Zero();
  // Where to let go, tried in order until one has a collision-free pose and path: heights of
  // the part's bottom above the bin rim (negative: inside the bin; lower means a softer landing)
  // and spots of the part's centre in the bin frame (the centre when empty). Spreading the parts
  // over the bin keeps them from landing on each other.
  std::vector<double> release_clearances_m = {-0.30, -0.15, 0.08};
  std::vector<Eigen::Vector2d> release_spots_m;
  // A release lower than this (part bottom above the rim) is reached by a free motion to the
  // pose this high over the spot, then a straight vertical line down: a blocked line rules the
  // release out in a few checks, where a search for a path to it would spend its whole budget.
  double descent_start_m = 0.08;
};

/// The motion to the release pose (vacuum off at its end) or why there is none.
struct PlacePlan {
  ArmFailure failure = ArmFailure::kNone;
  std::string message;
  ArmConfig q_release = ArmConfig::Zero();
  Eigen::Isometry3d X_WE_release = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WO_release = Eigen::Isometry3d::Identity();
  // "to_release", run before the vacuum goes off; after a descent into the bin also "retreat"
  // (the descent backwards, to run after the release).
  std::vector<ArmSegment> segments;
  double max_tilt_rad = 0.0;
  double total_time_s = 0.0;
  int searches = 0;        // free motions planned (each bounded by its check budget)
  int descents_tried = 0;  // straight lines down into the bin checked
  bool ok() const { return failure == ArmFailure::kNone; }
};

/// Plans release motions on a CollisionModel; attaches the part for the call and detaches it
/// before returning. The model's base pose (beside the bin) and scene are used as they are.
/// Feasibility first: a release is planned to only once its pose has a collision-free IK
/// solution and the straight descent to it is free; the free motion to the top of a spot's
/// descent is planned once per call and shared by every release height there.
class PlacePlanner {
 public:
  PlacePlanner(CollisionModel& model, GraspOptions options = {});
  PlacePlan plan(const PlaceRequest& request) const;

 private:
  CollisionModel& model_;
  GraspOptions options_;
  ArmPlanner planner_;
  TrajectoryTiming timing_;
};

}  // namespace evb::planning
