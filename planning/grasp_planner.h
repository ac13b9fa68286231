// Suction grasps (the paper's Algorithm 2): candidate suction points on a part's top face, the
// free motion to a pre-grasp pose, the straight approach and retreat along the cup axis, and the
// orientation-constrained lift to a safe pose above the tray; also IsReachable.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "planning/arm_planner.h"
#include "planning/arm_types.h"
#include "planning/collision_model.h"
#include "planning/part_geometry.h"
#include "planning/trajectory_timing.h"

namespace evb::planning {

/// Tuning shared by the grasp and place planners.
struct GraspOptions {
  double approach_distance_m = 0.10;  // straight approach/retreat along the cup axis
  double contact_zone_m = 0.03;       // near the part: no margin, the grasped part ignored
  double cup_radius_m = 0.02;         // suction points keep the cup on the face
  double safe_lift_m = 0.30;          // safe pose: the cup this far above the grasp point
  double tilt_tolerance_rad = 5.0 * M_PI / 180.0;
  OrientationMode orientation_mode = OrientationMode::kProjected;
  PlannerType planner = PlannerType::kRrtConnect;
  double time_limit_s = 5.0;  // per planned segment (a guard: searches end on their check budget)
  std::uint64_t seed = 1;
  int max_candidates = 9;
  TimingOptions timing;
};

/// One motion of a plan: the checked joint path and its timed trajectory.
struct ArmSegment {
  std::string name;  // "to_pregrasp", "approach", "retreat", "to_safe", "to_release"
  std::vector<ArmConfig> path;
  JointTrajectory trajectory;
};

/// A grasp problem: the part's estimated pose and geometry, its scene body (ignored in contact),
/// and the arm's current configuration. The model's base pose and scene are used as they are.
struct GraspRequest {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  PartGeometry part;
  int part_body_id = -1;
  ArmConfig q_start = ArmConfig::Zero();
};

/// A complete grasp or why there is none. Segments run in order; the vacuum goes on at the end of
/// "approach". X_EO is where the part sits on the cup once held.
struct GraspPlan {
  ArmFailure failure = ArmFailure::kNone;
  std::string message;
  int candidate = -1;  // index into candidatePoints()
  Eigen::Isometry3d X_WE_grasp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_EO = Eigen::Isometry3d::Identity();
  ArmConfig q_pregrasp = ArmConfig::Zero();
  ArmConfig q_grasp = ArmConfig::Zero();
  ArmConfig q_retreat = ArmConfig::Zero();
  ArmConfig q_safe = ArmConfig::Zero();
  std::vector<ArmSegment> segments;
  double rrt_plan_time_s = 0.0;  // the free-space to_pregrasp plan
  double total_time_s = 0.0;
  double max_tilt_rad = 0.0;  // along the executed retreat and to_safe trajectories
  bool ok() const { return failure == ArmFailure::kNone; }
};

/// Whether a part can be grasped from a base pose (the paper's IsObjectReachable).
struct Reachability {
  bool reachable = false;
  ArmFailure reason = ArmFailure::kNoIk;
  std::string message;  // why the closest suction point failed, when none is reachable
  int candidate = -1;
  ArmConfig q_grasp = ArmConfig::Zero();
  ArmConfig q_pregrasp = ArmConfig::Zero();
};

/// Plans grasps on a CollisionModel it may modify during a call (base pose for isReachable, the
/// held part for the retreat) and always restores before returning. Deterministic by seed.
class GraspPlanner {
 public:
  GraspPlanner(CollisionModel& model, GraspOptions options = {});

  GraspPlan plan(const GraspRequest& request) const;
  Reachability isReachable(const Eigen::Isometry3d& X_WO, const PartGeometry& part,
                           int part_body_id, const sim::Pose2& base_pose,
                           const ArmConfig& q_ref) const;
  /// Suction points in W on the face (centre first, then offsets nearer the shoulder first).
  std::vector<Eigen::Vector3d> candidatePoints(const Eigen::Isometry3d& X_WO,
                                               const PartGeometry& part) const;
  /// The cup pose that sucks at p_W through the face normal of a part at X_WO.
  static Eigen::Isometry3d cupPoseAt(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& p_W);
  const GraspOptions& options() const { return options_; }

 private:
  struct Approach;
  bool solveApproach(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& p_W,
                     const ArmConfig& q_ref, int part_body_id, Approach& out, ArmFailure& reason,
                     std::string& message) const;

  CollisionModel& model_;
  GraspOptions options_;
  ArmPlanner planner_;
  TrajectoryTiming timing_;
};

/// Times a checked path for execution: corners blended where the blended path stays valid under
/// `check`, otherwise stopping at corners (the path exactly). Shared by grasp and place.
JointTrajectory timeCheckedPath(const ArmPlanner& planner, const TrajectoryTiming& timing,
                                const std::vector<ArmConfig>& path, const CheckOptions& check,
                                TimingOptions options);

}  // namespace evb::planning
