// GraspPlanner: per candidate suction point, IK at contact, the straight approach (planned
// backwards from contact so it always ends on the face), the free-space plan to its start, the
// retreat with the part attached and the constrained lift to the safe pose.
#include "planning/grasp_planner.h"

#include <algorithm>
#include <chrono>

namespace evb::planning {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Detaches whatever the planner attached, on every return path.
struct DetachOnExit {
  CollisionModel& model;
  ~DetachOnExit() { model.detachPart(); }
};

std::string describeContact(const CollisionModel& model, const ArmConfig& q,
                            const CheckOptions& check) {
  const auto contact = model.findContact(q, check);
  return contact ? contact->a + " touches " + contact->b : "outside the joint limits";
}

// Largest tilt of the cup axis from axis_B along a trajectory, sampled every 2 ms.
double trajectoryTilt(const Kinematics& kin, const JointTrajectory& trajectory,
                      const Eigen::Vector3d& axis_B) {
  double worst = 0.0;
  const double T = trajectory.duration_s();
  for (double t = 0.0;; t += 0.002) {
    const double tt = std::min(t, T);
    worst = std::max(worst, angleBetween(kin.toolPose(trajectory.positionAt(tt)).linear().col(2),
                                         axis_B.normalized()));
    if (tt >= T) break;
  }
  return worst;
}

}  // namespace

struct GraspPlanner::Approach {
  ArmConfig q_grasp = ArmConfig::Zero();
  ArmConfig q_pregrasp = ArmConfig::Zero();
  Eigen::Isometry3d X_BE_grasp = Eigen::Isometry3d::Identity();
  std::vector<ArmConfig> path;  // pre-grasp -> contact
};

JointTrajectory timeCheckedPath(const ArmPlanner& planner, const TrajectoryTiming& timing,
                                const std::vector<ArmConfig>& path, const CheckOptions& check,
                                TimingOptions options) {
  if (options.max_blend_rad > 0.0 && path.size() > 2) {
    // The blends cut corners: check the path the trajectory really follows.
    const std::vector<ArmConfig> blended =
        timing.blendedPath(path, options.max_blend_rad, options.path_step_rad);
    const double margin = planner.model().options().margin_m;
    bool valid = true;
    std::size_t last = 0;
    for (std::size_t i = 1; i < blended.size() && valid; ++i) {
      if (i + 1 < blended.size() && (blended[i] - blended[last]).cwiseAbs().maxCoeff() < 0.02)
        continue;
      valid = planner.isSegmentValid(blended[last], blended[i], check, margin);
      last = i;
    }
    if (!valid) options.max_blend_rad = 0.0;
  }
  return timing.time(path, options);
}

GraspPlanner::GraspPlanner(CollisionModel& model, GraspOptions options)
    : model_(model),
      options_(std::move(options)),
      planner_(model),
      timing_(model.kinematics().limits()) {}

Eigen::Isometry3d GraspPlanner::cupPoseAt(const Eigen::Isometry3d& X_WO,
                                          const Eigen::Vector3d& p_W) {
  // Cup axis (+z of E) into the face (-z of O); x of E along x of O.
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
  X_WE.linear() = X_WO.linear() * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  X_WE.translation() = p_W;
  return X_WE;
}

std::vector<Eigen::Vector3d> GraspPlanner::candidatePoints(const Eigen::Isometry3d& X_WO,
                                                           const PartGeometry& part) const {
  // The cup seals while its centre is half a radius inside the face's edge (the gripper's rule in
  // sim/world.cpp); 5 mm more leave room for the tracker's error. On a narrow face next to a wall
  // (the L bracket's leg) the offsets away from the wall give the stem room the centre does not.
  const Eigen::Vector3d c = part.grasp_face_center_O;
  const double inset = 0.5 * options_.cup_radius_m + 0.005;
  const double hx = std::max(0.0, 0.5 * part.grasp_face_size_m.x() - inset);
  const double hy = std::max(0.0, 0.5 * part.grasp_face_size_m.y() - inset);
  std::vector<Eigen::Vector3d> offsets;
  for (double fx : {-0.5, 0.0, 0.5})
    for (double fy : {-0.5, 0.0, 0.5}) {
      const Eigen::Vector3d o(fx * hx, fy * hy, 0.0);
      if ((fx != 0.0 || fy != 0.0) && o.norm() < 0.005) continue;  // no room on a narrow face
      if (fx == 0.0 && fy == 0.0) continue;
      offsets.push_back(o);
    }
  const Kinematics& kin = model_.kinematics();
  const Eigen::Vector3d p_W_shoulder =
      model_.X_WB() * kin.linkPose(ArmConfig::Zero(), kin.linkIndex("iiwa_link_2")).translation();
  std::stable_sort(offsets.begin(), offsets.end(), [&](const auto& a, const auto& b) {
    return (X_WO * (c + a) - p_W_shoulder).norm() < (X_WO * (c + b) - p_W_shoulder).norm();
  });
  std::vector<Eigen::Vector3d> points{X_WO * c};
  for (const auto& o : offsets) points.push_back(X_WO * (c + o));
  return points;
}

bool GraspPlanner::solveApproach(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& p_W,
                                 const ArmConfig& q_ref, int part_body_id, Approach& out,
                                 ArmFailure& reason, std::string& message) const {
  const Kinematics& kin = model_.kinematics();
  const Eigen::Isometry3d X_BE = model_.X_WB().inverse() * cupPoseAt(X_WO, p_W);
  CheckOptions contact;
  contact.use_margin = false;
  contact.cup_contact_body_ids = {part_body_id};
  IkOptions ik;
  ik.free_axis_rotation = true;  // a round cup: any rotation about its axis grasps the same
  ik.seed = options_.seed;
  const IkResult r =
      kin.solveIk(X_BE, q_ref, ik, [&](const ArmConfig& q) { return model_.isValid(q, contact); });
  if (!r.ok) {
    reason = ArmFailure::kNoIk;
    message = r.converged_rejected > 0 ? "every IK solution at the suction point collides"
                                       : "suction point out of reach";
    return false;
  }
  out.q_grasp = r.q;
  out.X_BE_grasp = kin.toolPose(r.q);
  // Back off along the cup axis from contact; the approach is this line run backwards.
  CartesianRequest line;
  line.start = r.q;
  line.X_BE_goal = out.X_BE_grasp;
  line.X_BE_goal.translation() -= options_.approach_distance_m * out.X_BE_grasp.linear().col(2);
  line.contact_check = contact;
  line.contact_at_start = true;
  line.contact_zone_m = options_.contact_zone_m;
  // The margin is kept to everything but the part itself: the gripper runs down its own axis
  // beside the part's other faces (the L bracket's leg stands 28 mm from the cup axis, closer
  // than stem radius plus margin), so the part is only checked for real contact, below.
  line.check.ignored_body_ids = {part_body_id};
  const ArmPlanResult back = planner_.planCartesian(line);
  if (!back.ok()) {
    reason =
        back.failure == ArmFailure::kNoIk ? ArmFailure::kNoIk : ArmFailure::kCartesianPathBlocked;
    message = "approach: " + back.message;
    return false;
  }
  CheckOptions touch;
  touch.use_margin = false;
  const Eigen::Vector3d p_contact = out.X_BE_grasp.translation();
  const double step_m = std::max(model_.options().margin_m, 1e-3);
  for (std::size_t i = 1; i < back.path.size(); ++i) {
    if ((kin.toolPose(back.path[i - 1]).translation() - p_contact).norm() < options_.contact_zone_m)
      continue;
    if (!planner_.isSegmentValid(back.path[i - 1], back.path[i], touch, step_m)) {
      reason = ArmFailure::kCartesianPathBlocked;
      const std::optional<Contact> hit = model_.findContact(back.path[i], touch);
      message = "approach: the gripper touches the part above its face" +
                (hit ? " (" + hit->a + " touches " + hit->b + ")" : std::string());
      return false;
    }
  }
  out.path.assign(back.path.rbegin(), back.path.rend());
  out.q_pregrasp = out.path.front();
  return true;
}

Reachability GraspPlanner::isReachable(const Eigen::Isometry3d& X_WO, const PartGeometry& part,
                                       int part_body_id, const sim::Pose2& base_pose,
                                       const ArmConfig& q_ref) const {
  const sim::Pose2 saved = model_.basePose();
  model_.setBasePose(base_pose);
  Reachability out;
  const auto points = candidatePoints(X_WO, part);
  for (std::size_t k = 0; k < points.size() && int(k) < options_.max_candidates; ++k) {
    Approach a;
    std::string message;
    const bool ok = solveApproach(X_WO, points[k], q_ref, part_body_id, a, out.reason, message);
    if (k == 0) out.message = message;
    if (ok) {
      out.reachable = true;
      out.reason = ArmFailure::kNone;
      out.candidate = static_cast<int>(k);
      out.q_grasp = a.q_grasp;
      out.q_pregrasp = a.q_pregrasp;
      break;
    }
  }
  model_.setBasePose(saved);
  return out;
}

GraspPlan GraspPlanner::plan(const GraspRequest& request) const {
  const auto t0 = Clock::now();
  const Kinematics& kin = model_.kinematics();
  GraspPlan plan;
  const CheckOptions free_check;  // margin, self, held part, nothing ignored
  if (!kin.withinLimits(request.q_start, 1e-6) || !request.X_WO.matrix().allFinite()) {
    plan.failure = ArmFailure::kInvalidInput;
    plan.message = "start outside the joint limits or part pose not finite";
    return plan;
  }
  model_.detachPart();
  if (!model_.isValid(request.q_start, free_check)) {
    plan.failure = ArmFailure::kStartInCollision;
    plan.message = "start: " + describeContact(model_, request.q_start, free_check);
    plan.total_time_s = secondsSince(t0);
    return plan;
  }
  plan.failure = ArmFailure::kNoIk;
  plan.message = "no candidate suction point";
  const auto points = candidatePoints(request.X_WO, request.part);
  TimingOptions dense_timing = options_.timing;
  dense_timing.max_blend_rad = std::min(dense_timing.max_blend_rad, 0.01);
  // The failure reported is the one of the candidate that got farthest (approach, pre-grasp,
  // retreat, safe pose, lift): it says more than the last candidate's first check.
  int deepest_stage = -1;
  const auto fail = [&](int stage, ArmFailure failure, std::string message) {
    if (stage < deepest_stage) return;
    deepest_stage = stage;
    plan.failure = failure;
    plan.message = std::move(message);
  };
  for (std::size_t k = 0; k < points.size() && int(k) < options_.max_candidates; ++k) {
    Approach a;
    ArmFailure reason = ArmFailure::kNone;
    std::string message;
    if (!solveApproach(request.X_WO, points[k], request.q_start, request.part_body_id, a, reason,
                       message)) {
      fail(0, reason, "candidate " + std::to_string(k) + ": " + message);
      continue;
    }
    ArmPlanRequest free;
    free.start = request.q_start;
    free.goal = a.q_pregrasp;
    free.planner = options_.planner;
    free.time_limit_s = options_.time_limit_s;
    free.seed = options_.seed + k;
    const ArmPlanResult to_pregrasp = planner_.plan(free);
    plan.rrt_plan_time_s += to_pregrasp.total_time_s;
    if (!to_pregrasp.ok()) {
      fail(1, to_pregrasp.failure,
           "candidate " + std::to_string(k) + " to pre-grasp: " + to_pregrasp.message);
      continue;
    }

    // From contact on, the part moves with the cup.
    const Eigen::Isometry3d X_WE_grasp = model_.X_WB() * a.X_BE_grasp;
    const Eigen::Isometry3d X_EO = X_WE_grasp.inverse() * request.X_WO;
    model_.attachPart(request.part.shapes_O, X_EO, request.part_body_id);
    DetachOnExit detach{model_};
    CheckOptions lift_contact;
    lift_contact.use_margin = false;
    lift_contact.check_held_part = false;  // the part still rests on the tray
    lift_contact.ignored_body_ids = {request.part_body_id};
    CartesianRequest up;
    up.start = a.q_grasp;
    up.X_BE_goal = a.X_BE_grasp;
    up.X_BE_goal.translation() -= options_.approach_distance_m * a.X_BE_grasp.linear().col(2);
    // A part next to a tray wall rises along it: the lift checks real contact (the held part
    // included after the first contact_zone_m); the margin applies again from its end on.
    up.check.use_margin = false;
    up.contact_check = lift_contact;
    up.contact_at_start = true;
    up.contact_zone_m = options_.contact_zone_m;
    const ArmPlanResult retreat = planner_.planCartesian(up);
    if (!retreat.ok()) {
      fail(2,
           retreat.failure == ArmFailure::kNoIk ? ArmFailure::kNoIk
                                                : ArmFailure::kCartesianPathBlocked,
           "candidate " + std::to_string(k) + " retreat: " + retreat.message);
      continue;
    }
    const ArmConfig q_retreat = retreat.path.back();
    // The safe pose straight above the grasp point; near the edge of the arm's reach (a part at
    // the far side of the tray) a lower lift may be the only one with a collision-free IK.
    IkOptions ik;
    ik.seed = options_.seed;
    IkResult safe_ik;
    for (const double lift_fraction : {1.0, 0.6, 0.35}) {
      Eigen::Isometry3d X_BE_safe = kin.toolPose(q_retreat);
      X_BE_safe.translation() =
          a.X_BE_grasp.translation() + Eigen::Vector3d(0, 0, lift_fraction * options_.safe_lift_m);
      safe_ik = kin.solveIk(X_BE_safe, q_retreat, ik,
                            [&](const ArmConfig& q) { return model_.isValid(q, free_check); });
      if (safe_ik.ok) break;
    }
    if (!safe_ik.ok) {
      fail(3, ArmFailure::kNoIk,
           "candidate " + std::to_string(k) + ": no collision-free safe pose");
      continue;
    }
    ArmPlanRequest lift;
    lift.start = q_retreat;
    lift.goal = safe_ik.q;
    lift.planner = options_.planner;
    lift.time_limit_s = options_.time_limit_s;
    lift.seed = options_.seed + k;
    OrientationConstraint constraint;
    constraint.axis_B = kin.toolPose(q_retreat).linear().col(2);
    constraint.tolerance_rad = options_.tilt_tolerance_rad;
    constraint.mode = options_.orientation_mode;
    lift.orientation = constraint;
    const ArmPlanResult to_safe = planner_.plan(lift);
    if (!to_safe.ok()) {
      fail(4, to_safe.failure,
           "candidate " + std::to_string(k) + " to safe pose: " + to_safe.message);
      continue;
    }

    plan.failure = ArmFailure::kNone;
    plan.message.clear();
    plan.candidate = static_cast<int>(k);
    plan.X_WE_grasp = X_WE_grasp;
    plan.X_EO = X_EO;
    plan.q_pregrasp = a.q_pregrasp;
    plan.q_grasp = a.q_grasp;
    plan.q_retreat = q_retreat;
    plan.q_safe = safe_ik.q;
    model_.detachPart();
    plan.segments.push_back(
        {"to_pregrasp", to_pregrasp.path,
         timeCheckedPath(planner_, timing_, to_pregrasp.path, free_check, options_.timing)});
    plan.segments.push_back({"approach", a.path, timing_.time(a.path, dense_timing)});
    model_.attachPart(request.part.shapes_O, X_EO, request.part_body_id);
    plan.segments.push_back({"retreat", retreat.path, timing_.time(retreat.path, dense_timing)});
    plan.segments.push_back(
        {"to_safe", to_safe.path,
         timeCheckedPath(planner_, timing_, to_safe.path, free_check, dense_timing)});
    plan.max_tilt_rad =
        std::max(trajectoryTilt(kin, plan.segments[2].trajectory, constraint.axis_B),
                 trajectoryTilt(kin, plan.segments[3].trajectory, constraint.axis_B));
    plan.total_time_s = secondsSince(t0);
    return plan;
  }
  plan.total_time_s = secondsSince(t0);
  return plan;
}

}  // namespace evb::planning
