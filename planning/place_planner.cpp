// PlacePlanner: the release pose keeps the cup axis of the carry pose (vertical for a part lying
// flat) and turns the part about the vertical to line up with the bin; IK picks the closer of the
// two aligned yaws; the constrained planner keeps the tilt within tolerance on the way to the top
// of a straight descent into the bin, and the descent keeps the orientation exactly.
#include "planning/place_planner.h"

#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <string>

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
  // The part's orientation at a spot: of the two yaws that line it up with the bin, the one whose
  // pose IK reaches closer to the start (decided where the spot's motion ends, then kept on the
  // way down).
  const auto partPoseAt = [&](const Eigen::Vector2d& spot, double bottom_z, double flip) {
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
    X_WO.translation() = Eigen::Vector3d(spot_W.x(), spot_W.y(), bottom_z);
    return X_WO;
  };

  // Where a free motion ends at one spot and height (the top of a descent, or a release above
  // it), planned at most once per call.
  struct Target {
    double bottom_z = 0.0;
    bool ik_ok = false;
    ArmConfig q = ArmConfig::Zero();
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    bool searched = false;
    ArmPlanResult path;
  };
  struct Spot {
    std::deque<Target> targets;  // references stay valid as it grows
    double blocked_below_z = -std::numeric_limits<double>::infinity();  // descents end above it
  };
  std::vector<Spot> spot_states(spots.size());
  const auto targetAt = [&](std::size_t s, double bottom_z) -> Target& {
    for (Target& t : spot_states[s].targets)
      if (std::abs(t.bottom_z - bottom_z) < 1e-9) return t;
    Target t;
    t.bottom_z = bottom_z;
    double best = std::numeric_limits<double>::infinity();
    for (double flip : {0.0, M_PI}) {
      const Eigen::Isometry3d X_WO = partPoseAt(spots[s], bottom_z, flip);
      const Eigen::Isometry3d X_WE = X_WO * request.X_EO.inverse();
      const IkResult r = kin.solveIk(X_WB.inverse() * X_WE, request.q_start, ik,
                                     [&](const ArmConfig& q) { return model_.isValid(q, check); });
      if (!r.ok) continue;
      const double d = (r.q - request.q_start).norm();
      if (d < best) {
        best = d;
        t.ik_ok = true;
        t.q = r.q;
        t.X_WO = X_WO;
      }
    }
    spot_states[s].targets.push_back(t);
    return spot_states[s].targets.back();
  };
  const auto searchTo = [&](Target& t) -> const ArmPlanResult& {
    if (t.searched) return t.path;
    t.searched = true;
    ++plan.searches;
    ArmPlanRequest req;
    req.start = request.q_start;
    req.goal = t.q;
    req.planner = options_.planner;
    req.time_limit_s = options_.time_limit_s;
    req.seed = options_.seed;
    req.orientation = constraint;
    t.path = planner_.plan(req);
    return t.path;
  };

  // The failure reported is the one of the candidate that got farthest (pose, descent, motion).
  int deepest_stage = -1;
  const auto fail = [&](int stage, ArmFailure failure, std::string message) {
    if (stage < deepest_stage) return;
    deepest_stage = stage;
    plan.failure = failure;
    plan.message = std::move(message);
  };
  fail(0, ArmFailure::kNoIk, "no collision-free release pose above the bin");
  for (const double clearance : request.release_clearances_m) {
    const double release_z = rim_z + clearance;
    const bool descends = clearance < request.descent_start_m - 1e-9;
    for (std::size_t s = 0; s < spots.size(); ++s) {
      const std::string what =
          "release " + std::to_string(clearance) + " m, spot " + std::to_string(s) + ": ";
      if (descends && release_z <= spot_states[s].blocked_below_z) continue;
      // Feasibility first: the pose where the motion ends, then the straight line down from it.
      Target& top = targetAt(s, descends ? rim_z + request.descent_start_m : release_z);
      if (!top.ik_ok) continue;
      std::vector<ArmConfig> descent;
      if (descends) {
        ++plan.descents_tried;
        CartesianRequest line;
        line.start = top.q;
        Eigen::Isometry3d X_WO_release = top.X_WO;
        X_WO_release.translation().z() = release_z;
        line.X_BE_goal = X_WB.inverse() * X_WO_release * request.X_EO.inverse();
        line.check = check;
        line.keep_valid_prefix = true;
        ArmPlanResult down = planner_.planCartesian(line);
        if (!down.ok()) {
          // Every release at or below the height the line reached is blocked the same way.
          if (!down.path.empty()) {
            const Eigen::Isometry3d X_WO_reached =
                X_WB * kin.toolPose(down.path.back()) * request.X_EO;
            spot_states[s].blocked_below_z =
                std::max(spot_states[s].blocked_below_z, X_WO_reached.translation().z() - 1e-6);
          }
          fail(1, ArmFailure::kCartesianPathBlocked, what + "descent: " + down.message);
          continue;
        }
        descent = std::move(down.path);
      }
      const ArmPlanResult& path = searchTo(top);
      plan.max_tilt_rad = path.max_tilt_rad;  // also when the path tilts too far (joint-5 mode)
      if (!path.ok()) {
        fail(2, path.failure, what + "to the bin: " + path.message);
        continue;
      }
      std::vector<ArmConfig> full = path.path;
      if (!descent.empty()) full.insert(full.end(), descent.begin() + 1, descent.end());
      plan.failure = ArmFailure::kNone;
      plan.message.clear();
      plan.q_release = full.back();
      plan.X_WO_release = top.X_WO;
      plan.X_WO_release.translation().z() = release_z;
      plan.X_WE_release = plan.X_WO_release * request.X_EO.inverse();
      plan.max_tilt_rad = std::max(path.max_tilt_rad, planner_.maxTilt(full, constraint.axis_B));
      TimingOptions timing = options_.timing;
      timing.max_blend_rad = std::min(timing.max_blend_rad, 0.01);
      plan.segments.push_back(
          {"to_release", full, timeCheckedPath(planner_, timing_, full, check, timing)});
      if (!descent.empty()) {
        // Out of the bin the way it came, straight up: the released part lies just under the
        // cup, and a free motion from there could drag it over the wall.
        std::vector<ArmConfig> up(descent.rbegin(), descent.rend());
        plan.segments.push_back({"retreat", up, timing_.time(up, timing)});
      }
      plan.total_time_s = elapsed();
      return plan;
    }
  }
  plan.total_time_s = elapsed();
  return plan;
}

}  // namespace evb::planning
