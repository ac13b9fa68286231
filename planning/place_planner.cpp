// PlacePlanner: the release pose keeps the cup axis of the carry pose (vertical for a part lying
// flat) and turns the part about the vertical to line up with the bin; IK picks the closer of the
// two aligned yaws; the constrained planner keeps the tilt within tolerance on the way.
#include "planning/place_planner.h"

#include <chrono>
#include <cmath>
#include <limits>

namespace evb::planning {

PlacePlanner::PlacePlanner(CollisionModel& model, GraspOptions options)
    : model_(model),
      options_(std::move(options)),
      planner_(model),
      timing_(model.kinematics().limits()) {}

PlacePlan PlacePlanner::plan(const PlaceRequest& request) const {
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const Kinematics& kin = model_.kinematics();
  PlacePlan plan;
  if (!kin.withinLimits(request.q_start, 1e-6)) {
    plan.failure = ArmFailure::kInvalidInput;
    plan.message = "start outside the joint limits";
    return plan;
  }
  model_.attachPart(request.part.shapes_O, request.X_EO, request.part_body_id);
  struct Detach {
    CollisionModel& m;
    ~Detach() { m.detachPart(); }
  } detach{model_};
  const CheckOptions check;
  if (!model_.isValid(request.q_start, check)) {
    const auto contact = model_.findContact(request.q_start, check);
    plan.failure = ArmFailure::kStartInCollision;
    plan.message = "start: " + (contact ? contact->a + " touches " + contact->b : std::string("?"));
    plan.total_time_s = elapsed();
    return plan;
  }

  const Eigen::Isometry3d X_WB = model_.X_WB();
  const Eigen::Isometry3d X_WE_start = X_WB * kin.toolPose(request.q_start);
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d axis_W = X_WE_start.linear().col(2);
  const bool vertical = angleBetween(axis_W, down) <= options_.tilt_tolerance_rad;
  const Eigen::Isometry3d X_WO_start = X_WE_start * request.X_EO;
  const double bin_yaw = std::atan2(request.X_W_bin.linear()(1, 0), request.X_W_bin.linear()(0, 0));
  const double part_yaw = std::atan2(X_WO_start.linear()(1, 0), X_WO_start.linear()(0, 0));
  const double rim_z = request.X_W_bin.translation().z() + request.bin_size_m.z();
  std::vector<Eigen::Vector2d> spots = request.release_spots_m;
  if (spots.empty()) spots.push_back(Eigen::Vector2d::Zero());
  OrientationConstraint constraint;
  constraint.axis_B = X_WB.linear().transpose() * (vertical ? down : axis_W);
  constraint.tolerance_rad = options_.tilt_tolerance_rad;
  constraint.mode = options_.orientation_mode;

  IkOptions ik;
  ik.seed = options_.seed;
  plan.failure = ArmFailure::kNoIk;
  plan.message = "no collision-free release pose above the bin";
  for (const double clearance : request.release_clearances_m) {
    for (const Eigen::Vector2d& spot : spots) {
      // The release pose: of the two yaws that line the part up with the bin, the closer in IK.
      double best = std::numeric_limits<double>::infinity();
      bool found = false;
      ArmConfig q_release = ArmConfig::Zero();
      Eigen::Isometry3d X_WE_release = Eigen::Isometry3d::Identity();
      Eigen::Isometry3d X_WO_release = Eigen::Isometry3d::Identity();
      for (double flip : {0.0, M_PI}) {
        // Turn the carried part about the vertical so its x lies along the bin's x (or reversed).
        const double dyaw = std::remainder(bin_yaw + flip - part_yaw, 2.0 * M_PI);
        Eigen::Isometry3d X_WO = X_WO_start;
        X_WO.linear() = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()) * X_WO_start.linear();
        if (vertical) {
          // Level the part exactly: the cup axis straight down.
          const Eigen::Vector3d x =
              (X_WO.linear().col(0) -
               X_WO.linear().col(0).dot(Eigen::Vector3d::UnitZ()) * Eigen::Vector3d::UnitZ())
                  .normalized();
          X_WO.linear().col(0) = x;
          X_WO.linear().col(2) = Eigen::Vector3d::UnitZ();
          X_WO.linear().col(1) = Eigen::Vector3d::UnitZ().cross(x);
        }
        const Eigen::Vector3d spot_W = request.X_W_bin * Eigen::Vector3d(spot.x(), spot.y(), 0.0);
        X_WO.translation() = Eigen::Vector3d(spot_W.x(), spot_W.y(), rim_z + clearance);
        const Eigen::Isometry3d X_WE = X_WO * request.X_EO.inverse();
        const IkResult r =
            kin.solveIk(X_WB.inverse() * X_WE, request.q_start, ik,
                        [&](const ArmConfig& q) { return model_.isValid(q, check); });
        if (!r.ok) continue;
        const double d = (r.q - request.q_start).norm();
        if (d < best) {
          best = d;
          found = true;
          q_release = r.q;
          X_WE_release = X_WE;
          X_WO_release = X_WO;
        }
      }
      if (!found) continue;
      ArmPlanRequest req;
      req.start = request.q_start;
      req.goal = q_release;
      req.planner = options_.planner;
      req.time_limit_s = options_.time_limit_s;
      req.seed = options_.seed;
      req.orientation = constraint;
      const ArmPlanResult path = planner_.plan(req);
      plan.max_tilt_rad = path.max_tilt_rad;  // also when the path tilts too far (joint-5 mode)
      if (!path.ok()) {
        plan.failure = path.failure;
        plan.message = "to release: " + path.message;
        continue;
      }
      plan.failure = ArmFailure::kNone;
      plan.message.clear();
      plan.q_release = q_release;
      plan.X_WE_release = X_WE_release;
      plan.X_WO_release = X_WO_release;
      TimingOptions timing = options_.timing;
      timing.max_blend_rad = std::min(timing.max_blend_rad, 0.01);
      plan.segments.push_back(
          {"to_release", path.path, timeCheckedPath(planner_, timing_, path.path, check, timing)});
      plan.total_time_s = elapsed();
      return plan;
    }
  }
  plan.total_time_s = elapsed();
  return plan;
}

}  // namespace evb::planning
