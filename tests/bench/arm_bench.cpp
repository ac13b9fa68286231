// Arm planning figures: over grasp targets sampled on the tray, each planned from the
// nearest candidate base pose on the part's side, starting at LookAtTable: IK time, RRTConnect
// time to the pre-grasp, grasp plan success over reachable targets, and the largest cup tilt along
// the executed (densely sampled) constrained lift, on the arm test scene
// (tests/planning/arm_test_scene.h). Also RRT (single tree, the paper's planner) on a subset, and
// the time of one collision check (fast path and FCL alone) on configurations of those plans.
#include <algorithm>
#include <chrono>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "planning/grasp_planner.h"
#include "planning/kinematics.h"
#include "planning/part_geometry.h"
#include "planning/place_planner.h"
#include "tests/bench/suites.h"
#include "tests/planning/arm_test_scene.h"

namespace evb::bench {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace

void runArmBench(const Options& options, std::vector<Figure>& figures) {
  using namespace evb::planning;
  const Kinematics kin =
      Kinematics(sim::RobotModel::load(options.source_root + "/assets/robot/kmr_iiwa.json"));
  const auto geometry = loadPartGeometries(options.source_root + "/assets/parts/catalog.json");
  const planning::testing::ArmTestScene scene =
      planning::testing::makeArmTestScene(geometry, false);
  const ArmConfig look = Eigen::Map<const ArmConfig>(scene.look_at_table_rad.data());
  CollisionModel model(kin);
  GraspPlanner grasp(model);
  // The same cell checked by FCL alone (the collision model before its fast path), for the
  // arm_check figures: both time the same configurations.
  CollisionOptions fcl_only;
  fcl_only.fast_checks = false;
  CollisionModel exact_model(kin, fcl_only);
  std::vector<double> check_ns, fcl_check_ns;
  const std::uint64_t pairs_at_start = model.stats().pair_tests;
  const std::uint64_t exact_at_start = model.stats().exact_pairs;

  const int n_targets = options.quick ? 30 : 200;
  const int n_rrt = options.quick ? 5 : 40;
  std::mt19937_64 rng(2021);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // The arm's home (kmr_iiwa.json arm.home_rad) points away from the table: from there the free
  // motion to the pre-grasp needs a real plan, unlike from LookAtTable just above the tray.
  ArmConfig home;
  home << 0.0, -0.5, 0.0, 1.6, 0.0, -1.0, 0.0;
  std::vector<double> ik_ms, look_ms, home_ms, grasp_ms, rrt_single_ms;
  int reachable = 0, planned = 0, direct = 0, rrt_single_tried = 0, rrt_single_ok = 0;
  int home_tried = 0, home_ok = 0;
  // Place into the class's bin from the grasp's safe pose, with the projected constraint and
  // with the paper's joint-5 workaround.
  const int n_place = options.quick ? 5 : 40;
  int place_tried = 0, place_ok = 0, j5_ok = 0;
  double place_tilt = 0.0, j5_tilt = 0.0;
  std::vector<double> place_ms;
  double max_tilt = 0.0;
  for (int t = 0; t < n_targets; ++t) {
    // A part of a random class, lying flat at a random pose on the tray floor.
    const sim::PartClass c = sim::kAllPartClasses[rng() % 4];
    const PartGeometry& g = geometry.at(c);
    const double half_diag = 0.5 * g.grasp_face_size_m.norm();
    const Eigen::Vector2d range = scene.tray_inner_half - Eigen::Vector2d::Constant(half_diag);
    const double x = (2 * u(rng) - 1) * std::max(0.0, range.x());
    const double y = (2 * u(rng) - 1) * std::max(0.0, range.y());
    const Eigen::Isometry3d X_WO =
        planning::testing::partPose(x, y, scene.tray_top_z, (2 * u(rng) - 1) * M_PI);
    sim::SceneGeometry world = scene.scene;
    sim::SceneBody body;
    body.id = 900;
    body.name = std::string(sim::toString(c)) + "_1";
    body.kind = sim::BodyKind::kPart;
    body.shapes = g.shapes_O;
    body.X_WB = X_WO;
    world.bodies.push_back(body);
    model.setScene(world);
    const sim::Pose2 base = scene.nearestBasePose(X_WO.translation());
    model.setBasePose(base);

    // IK alone: the cup on the face centre, collision-free in contact.
    CheckOptions contact;
    contact.use_margin = false;
    contact.ignored_body_ids = {body.id};
    IkOptions ik;
    ik.free_axis_rotation = true;
    const Eigen::Isometry3d X_BE =
        model.X_WB().inverse() * GraspPlanner::cupPoseAt(X_WO, X_WO * g.grasp_face_center_O);
    auto t0 = Clock::now();
    kin.solveIk(X_BE, look, ik, [&](const ArmConfig& q) { return model.isValid(q, contact); });
    ik_ms.push_back(msSince(t0));

    const Reachability r = grasp.isReachable(X_WO, g, body.id, base, look);
    if (!r.reachable) continue;
    ++reachable;
    GraspRequest request;
    request.X_WO = X_WO;
    request.part = g;
    request.part_body_id = body.id;
    request.q_start = look;
    t0 = Clock::now();
    const GraspPlan plan = grasp.plan(request);
    grasp_ms.push_back(msSince(t0));
    if (!plan.ok()) continue;
    ++planned;
    look_ms.push_back(plan.rrt_plan_time_s * 1e3);
    {
      // What a planner checks here: random configurations, and configurations along the grasp's
      // motions (close to the tray and the part), with the margin, at this base pose.
      exact_model.setScene(world);
      exact_model.setBasePose(model.basePose());
      std::vector<ArmConfig> configs;
      // Its own generator: the targets stay those of the bench without these figures.
      std::mt19937_64 check_rng(7919 + t);
      for (int i = 0; i < 20; ++i) {
        ArmConfig q;
        for (int j = 0; j < kArmDof; ++j)
          q[j] = kin.limits().lower_rad[j] +
                 u(check_rng) * (kin.limits().upper_rad[j] - kin.limits().lower_rad[j]);
        configs.push_back(q);
      }
      for (const ArmSegment& segment : plan.segments)
        for (std::size_t k = 1; k < segment.path.size(); ++k)
          for (double f : {0.25, 0.75})
            configs.push_back(segment.path[k - 1] + f * (segment.path[k] - segment.path[k - 1]));
      // Each configuration checked a few times in a row: the clock's own cost stays out of it.
      constexpr int kRepeats = 4;
      for (const ArmConfig& q : configs) {
        bool fast_valid = false, fcl_valid = false;
        auto tc = Clock::now();
        for (int r = 0; r < kRepeats; ++r) fast_valid = model.isValid(q);
        check_ns.push_back(msSince(tc) * 1e6 / kRepeats);
        tc = Clock::now();
        for (int r = 0; r < kRepeats; ++r) fcl_valid = exact_model.isValid(q);
        fcl_check_ns.push_back(msSince(tc) * 1e6 / kRepeats);
        if (fast_valid != fcl_valid)
          throw std::runtime_error("arm bench: the fast collision check disagrees with FCL");
      }
    }
    if (plan.segments[0].path.size() == 2) ++direct;
    max_tilt = std::max(max_tilt, plan.max_tilt_rad);

    if (place_tried < n_place) {
      const planning::testing::TestBin* bin = nullptr;
      for (const auto& b : scene.bins)
        if (b.part_class == c) bin = &b;
      ++place_tried;
      const sim::Pose2 saved = model.basePose();
      model.setBasePose(bin->place_base_pose);
      PlaceRequest place;
      place.X_W_bin = planning::testing::partPose(bin->pose.x, bin->pose.y, 0.0, bin->pose.yaw);
      place.bin_size_m = bin->size_m;
      place.part = g;
      place.X_EO = plan.X_EO;
      place.part_body_id = body.id;
      place.q_start = plan.q_safe;
      GraspOptions projected_options, joint5_options;
      joint5_options.orientation_mode = OrientationMode::kJoint5Limit;
      t0 = Clock::now();
      const PlacePlan projected = PlacePlanner(model, projected_options).plan(place);
      place_ms.push_back(msSince(t0));
      if (projected.ok()) {
        ++place_ok;
        place_tilt = std::max(place_tilt, projected.max_tilt_rad);
      }
      const PlacePlan joint5 = PlacePlanner(model, joint5_options).plan(place);
      if (joint5.ok()) ++j5_ok;
      // A joint-5 path that tilts too far is reported as a failure; its tilt still counts here.
      if (joint5.ok() || joint5.failure == ArmFailure::kConstraintNotSatisfiable)
        j5_tilt = std::max(j5_tilt, joint5.max_tilt_rad);
      model.setBasePose(saved);
    }

    ArmPlanner planner(model);
    if (model.isValid(home)) {
      ++home_tried;
      ArmPlanRequest from_home;
      from_home.start = home;
      from_home.goal = plan.q_pregrasp;
      from_home.seed = static_cast<std::uint64_t>(t + 1);
      const ArmPlanResult h = planner.plan(from_home);
      if (h.ok()) {
        ++home_ok;
        home_ms.push_back(h.total_time_s * 1e3);
      }
      if (h.ok() && h.path.size() > 2 && rrt_single_tried < n_rrt) {
        // The same problem (one that needed a tree) for the single-tree RRT.
        ++rrt_single_tried;
        from_home.planner = PlannerType::kRrt;
        from_home.time_limit_s = 1.0;
        const ArmPlanResult single = planner.plan(from_home);
        if (single.ok()) {
          ++rrt_single_ok;
          rrt_single_ms.push_back(single.total_time_s * 1e3);
        }
      }
    }
  }
  const double success = reachable > 0 ? double(planned) / reachable : 0.0;
  figures.push_back({"ik_ms_median", percentile(ik_ms, 0.5), "ms", ""});
  // RRTConnect from home to the pre-grasp (the harder start), then from LookAtTable.
  figures.push_back({"rrt_plan_ms_median", percentile(home_ms, 0.5), "ms", "<= 0.2"});
  figures.push_back({"rrt_plan_ms_p95", percentile(home_ms, 0.95), "ms", "<= 1"});
  figures.push_back(
      {"rrt_plan_from_home_success_rate", home_tried ? double(home_ok) / home_tried : 0.0, "", ""});
  figures.push_back({"rrt_plan_from_look_ms_median", percentile(look_ms, 0.5), "ms", ""});
  figures.push_back({"rrt_plan_from_look_ms_p95", percentile(look_ms, 0.95), "ms", ""});
  figures.push_back({"arm_plan_success_rate", success, "", ">= 0.99"});
  figures.push_back(
      {"arm_reachable_targets", double(reachable), "of " + std::to_string(n_targets), ""});
  figures.push_back(
      {"arm_direct_to_pregrasp_fraction", planned ? double(direct) / planned : 0.0, "", ""});
  figures.push_back({"grasp_plan_ms_median", percentile(grasp_ms, 0.5), "ms", ""});
  figures.push_back({"constrained_plan_max_tilt_deg", max_tilt * 180.0 / M_PI, "deg", "<= 5"});
  figures.push_back(
      {"place_plan_success_rate", place_tried ? double(place_ok) / place_tried : 0.0, "", ""});
  figures.push_back({"place_plan_ms_median", percentile(place_ms, 0.5), "ms", "<= 50"});
  figures.push_back({"place_plan_ms_p95", percentile(place_ms, 0.95), "ms", ""});
  figures.push_back({"place_max_tilt_deg", place_tilt * 180.0 / M_PI, "deg", "<= 1"});
  figures.push_back({"arm_check_ns_median", percentile(check_ns, 0.5), "ns", "<= 500"});
  figures.push_back({"arm_check_ns_p95", percentile(check_ns, 0.95), "ns", ""});
  figures.push_back({"arm_check_fcl_ns_median", percentile(fcl_check_ns, 0.5), "ns", ""});
  const double pair_tests = double(model.stats().pair_tests - pairs_at_start);
  figures.push_back(
      {"arm_check_exact_pair_fraction",
       pair_tests > 0 ? double(model.stats().exact_pairs - exact_at_start) / pair_tests : 0.0, "",
       ""});
  figures.push_back({"joint5_workaround_place_success_rate",
                     place_tried ? double(j5_ok) / place_tried : 0.0, "", ""});
  figures.push_back({"joint5_workaround_max_tilt_deg", j5_tilt * 180.0 / M_PI, "deg", ""});
  figures.push_back({"rrt_single_tree_problems", double(rrt_single_tried), "", ""});
  if (rrt_single_tried > 0) {
    figures.push_back({"rrt_single_tree_success_rate", double(rrt_single_ok) / rrt_single_tried,
                       "(1 s limit)", ""});
    figures.push_back({"rrt_single_tree_plan_ms_median", percentile(rrt_single_ms, 0.5), "ms", ""});
  }
}

}  // namespace evb::bench
