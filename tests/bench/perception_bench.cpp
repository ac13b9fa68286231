// Object pose tracker figures: over rendered mission-like views of each class (sim's
// Embree camera, the part in the tray among others, camera 0.4-1.0 m above it looking down or
// obliquely), clicks by the simulated operator (sigma 2 px): pose errors in the camera frame,
// acceptance, rejection of wrong initialisations, time, and the map-frame error after a
// localisation error is composed in; edges-only against edges + dense depth on the same views;
// the gate metrics' distributions (calibration). The views are rendered shaded (the workshop's
// lamp, skylight and shadows: the default camera); the headline figures are repeated with suffix
// `_flat` on the same views and clicks rendered flat. EVB_BENCH_VERBOSE=1 prints every trial.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "perception/simulated_operator.h"
#include "perception/tracker.h"
#include "tests/bench/suites.h"
#include "tests/perception/tray_scene.h"

namespace evb::bench {
namespace {

using perception::OperatorFault;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// The localisation error model: AMCL-like base error (sigma 10 mm in x and y, 0.3 deg in yaw
// about the base centre, taken 0.6 m from the camera's foot print) in the camera pose estimate.
Eigen::Isometry3d estimatedCameraPose(const Eigen::Isometry3d& X_WC_true, std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Vector3d camera = X_WC_true.translation();
  const double away = std::atan2(camera.y(), camera.x());
  const Eigen::Vector3d base(camera.x() + 0.6 * std::cos(away), camera.y() + 0.6 * std::sin(away),
                             0.0);
  const double yaw = 0.3 * M_PI / 180.0 * gauss(rng);
  const Eigen::Isometry3d error =
      Eigen::Translation3d(0.010 * gauss(rng), 0.010 * gauss(rng), 0) * Eigen::Translation3d(base) *
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(-base);
  return error * X_WC_true;
}

}  // namespace

// Runs every trial on views lit by `lighting`. `full`: every figure; otherwise only the headline
// accuracy and gate figures, named with `suffix`.
void evaluateTracker(const Options& options, const sim::Lighting& lighting, bool full,
                     const std::string& suffix, std::vector<Figure>& figures) {
  const int views_per_class = options.quick ? 6 : 50;
  const perception::TrackerConfig config;
  perception::Tracker tracker(perception::defaultModelsDir(options.source_root), config);
  // The same views and clicks through an edges-only tracker: why dense depth is on by default.
  perception::TrackerConfig edges_config = config;
  edges_config.use_depth = false;
  perception::Tracker edges_tracker(perception::defaultModelsDir(options.source_root),
                                    edges_config);
  const int compare_views = full ? (options.quick ? 3 : 15) : 0;
  std::vector<double> cmp_edges_mm, cmp_edges_deg, cmp_edges_ms, cmp_depth_mm, cmp_depth_deg,
      cmp_depth_ms;
  perception::test::TrayScene scene(17, options.source_root, lighting);
  perception::SimulatedOperator op(23);
  std::mt19937_64 rng(29);
  std::mt19937_64 loc_rng(31);
  const OperatorFault faults[] = {OperatorFault::kWrongOrder, OperatorFault::kWrongPart,
                                  OperatorFault::kFarFromCorners};

  std::vector<double> trans_mm, rot_deg, map_mm, ms, cpu_ms;
  std::vector<double> init_res, click_res, proj_err, edge_share, depth_share;
  std::vector<double> bad_init_res, bad_click_res, bad_proj_err, bad_edge_share, bad_depth_share;
  int accepted = 0, trials = 0, wrong = 0, wrong_rejected = 0;
  int wrong_by_fault[3] = {0, 0, 0}, rejected_by_fault[3] = {0, 0, 0};
  for (const auto cls : sim::kAllPartClasses) {
    const auto& model = tracker.model(cls);
    std::vector<double> class_trans;
    for (int i = 0; i < views_per_class; ++i) {
      const auto view = scene.randomView(model, rng);
      const auto answer = op.click(model, view.X_CO_true, view.frame.intrinsics);
      const auto r = tracker.track(view.frame, cls, answer.points);
      ++trials;
      ms.push_back(r.elapsed_ms);
      cpu_ms.push_back(r.cpu_ms);
      init_res.push_back(r.init_residual_px);
      click_res.push_back(r.click_residual_px);
      proj_err.push_back(r.projection_error_deg);
      edge_share.push_back(r.valid_edge_share);
      depth_share.push_back(r.depth_inlier_share);
      if (std::getenv("EVB_BENCH_VERBOSE") != nullptr) {
        const auto e = perception::poseError(model, r.X_CO, view.X_CO_true);
        std::fprintf(stderr,
                     "%-15s z %.2f %s err %.2f mm %.2f deg init %.1f click %.1f proj %.1f edges "
                     "%.2f depth %.2f %.1f ms %s\n",
                     std::string(sim::toString(cls)).c_str(), view.X_CO_true.translation().z(),
                     r.accepted() ? "ok " : "REJ", 1e3 * e[0], e[1] * 180 / M_PI,
                     r.init_residual_px, r.click_residual_px, r.projection_error_deg,
                     r.valid_edge_share, r.depth_inlier_share, r.cpu_ms, r.reason.c_str());
      }
      if (i < compare_views) {
        const auto re = edges_tracker.track(view.frame, cls, answer.points);
        const auto ee = perception::poseError(model, re.X_CO, view.X_CO_true);
        const auto ed = perception::poseError(model, r.X_CO, view.X_CO_true);
        cmp_edges_mm.push_back(1e3 * ee[0]);
        cmp_edges_deg.push_back(ee[1] * 180.0 / M_PI);
        cmp_edges_ms.push_back(re.cpu_ms);
        cmp_depth_mm.push_back(1e3 * ed[0]);
        cmp_depth_deg.push_back(ed[1] * 180.0 / M_PI);
        cmp_depth_ms.push_back(r.cpu_ms);
      }
      if (r.accepted()) {
        ++accepted;
        const auto err = perception::poseError(model, r.X_CO, view.X_CO_true);
        trans_mm.push_back(1e3 * err[0]);
        class_trans.push_back(1e3 * err[0]);
        rot_deg.push_back(err[1] * 180.0 / M_PI);
        const Eigen::Isometry3d X_WO =
            perception::objectPoseInWorld(estimatedCameraPose(view.X_WC, loc_rng), r.X_CO);
        map_mm.push_back(1e3 * perception::poseError(model, X_WO, view.target.X_WO)[0]);
      }
      // The same view with a wrong initialisation.
      const int f = i % 3;
      std::vector<perception::DecoyPart> decoys;
      for (const auto& other : view.others) {
        decoys.push_back({&tracker.model(other.part_class), view.X_WC.inverse() * other.X_WO});
      }
      const auto bad =
          op.clickWithFault(model, view.X_CO_true, view.frame.intrinsics, faults[f], decoys);
      const auto rb = tracker.track(view.frame, cls, bad.points);
      ++wrong;
      ++wrong_by_fault[f];
      if (std::getenv("EVB_BENCH_VERBOSE") != nullptr && rb.accepted()) {
        const auto e = perception::poseError(model, rb.X_CO, view.X_CO_true);
        std::fprintf(stderr, "%-15s WRONG-INIT ACCEPTED %s err %.2f mm %.2f deg\n",
                     std::string(sim::toString(cls)).c_str(),
                     std::string(perception::toString(faults[f])).c_str(), 1e3 * e[0],
                     e[1] * 180 / M_PI);
      }
      if (!rb.accepted()) {
        ++wrong_rejected;
        ++rejected_by_fault[f];
      }
      if (rb.verdict != perception::Verdict::kInvalidInput && rb.init_residual_px > 0) {
        bad_init_res.push_back(rb.init_residual_px);
        if (rb.projection_error_deg < 90.0) {
          bad_click_res.push_back(rb.click_residual_px);
          bad_proj_err.push_back(rb.projection_error_deg);
          bad_edge_share.push_back(rb.valid_edge_share);
          bad_depth_share.push_back(rb.depth_inlier_share);
        }
      }
    }
    figures.push_back({"tracker_trans_err_mm_median_" + std::string(sim::toString(cls)) + suffix,
                       quantile(class_trans, 0.5), "mm", ""});
  }
  if (!full) {
    figures.push_back({"tracker_trans_err_mm_median" + suffix, quantile(trans_mm, 0.5), "mm", ""});
    figures.push_back({"tracker_rot_err_deg_median" + suffix, quantile(rot_deg, 0.5), "deg", ""});
    figures.push_back({"tracker_trans_err_mm_p95" + suffix, quantile(trans_mm, 0.95), "mm", ""});
    figures.push_back(
        {"tracker_accept_rate" + suffix, static_cast<double>(accepted) / trials, "", ""});
    figures.push_back({"tracker_wrong_init_reject_rate" + suffix,
                       static_cast<double>(wrong_rejected) / wrong, "", ""});
    figures.push_back({"gate_edge_share_good_p01" + suffix, quantile(edge_share, 0.01), "", ""});
    return;
  }
  figures.push_back({"tracker_trans_err_mm_median", quantile(trans_mm, 0.5), "mm", "<= 1"});
  figures.push_back({"tracker_rot_err_deg_median", quantile(rot_deg, 0.5), "deg", "<= 0.3"});
  figures.push_back({"tracker_trans_err_mm_p95", quantile(trans_mm, 0.95), "mm", ""});
  figures.push_back({"tracker_rot_err_deg_p95", quantile(rot_deg, 0.95), "deg", ""});
  figures.push_back({"tracker_accept_rate", static_cast<double>(accepted) / trials, "", ">= 0.98"});
  figures.push_back({"tracker_wrong_init_reject_rate", static_cast<double>(wrong_rejected) / wrong,
                     "", ">= 0.95"});
  const char* fault_names[] = {"wrong_order", "wrong_part", "far"};
  for (int f = 0; f < 3; ++f) {
    figures.push_back({std::string("tracker_reject_rate_") + fault_names[f],
                       static_cast<double>(rejected_by_fault[f]) / std::max(1, wrong_by_fault[f]),
                       "", ""});
  }
  figures.push_back({"tracker_ms", quantile(ms, 0.5), "ms", "<= 20"});
  figures.push_back({"tracker_ms_p95", quantile(ms, 0.95), "ms", ""});
  figures.push_back({"tracker_cpu_ms", quantile(cpu_ms, 0.5), "ms", ""});
  figures.push_back({"tracker_cpu_ms_p95", quantile(cpu_ms, 0.95), "ms", ""});
  figures.push_back({"tracker_map_err_mm_median", quantile(map_mm, 0.5), "mm", ""});
  figures.push_back(
      {"tracker_cmp_edges_trans_err_mm_median", quantile(cmp_edges_mm, 0.5), "mm", ""});
  figures.push_back(
      {"tracker_cmp_edges_rot_err_deg_median", quantile(cmp_edges_deg, 0.5), "deg", ""});
  figures.push_back({"tracker_cmp_edges_trans_err_mm_p90", quantile(cmp_edges_mm, 0.9), "mm", ""});
  figures.push_back({"tracker_cmp_edges_cpu_ms", quantile(cmp_edges_ms, 0.5), "ms", ""});
  figures.push_back(
      {"tracker_cmp_depth_trans_err_mm_median", quantile(cmp_depth_mm, 0.5), "mm", ""});
  figures.push_back(
      {"tracker_cmp_depth_rot_err_deg_median", quantile(cmp_depth_deg, 0.5), "deg", ""});
  figures.push_back({"tracker_cmp_depth_trans_err_mm_p90", quantile(cmp_depth_mm, 0.9), "mm", ""});
  figures.push_back({"tracker_cmp_depth_cpu_ms", quantile(cmp_depth_ms, 0.5), "ms", ""});
  // Gate calibration: the good clicks' tail against the wrong ones' bulk.
  figures.push_back({"gate_init_residual_px_good_p99", quantile(init_res, 0.99), "px", ""});
  figures.push_back({"gate_init_residual_px_wrong_p10", quantile(bad_init_res, 0.10), "px", ""});
  figures.push_back({"gate_click_residual_px_good_p99", quantile(click_res, 0.99), "px", ""});
  figures.push_back({"gate_click_residual_px_wrong_p10", quantile(bad_click_res, 0.10), "px", ""});
  figures.push_back({"gate_projection_error_deg_good_p99", quantile(proj_err, 0.99), "deg", ""});
  figures.push_back(
      {"gate_projection_error_deg_wrong_p10", quantile(bad_proj_err, 0.1), "deg", ""});
  figures.push_back({"gate_edge_share_good_p01", quantile(edge_share, 0.01), "", ""});
  figures.push_back({"gate_edge_share_wrong_p90", quantile(bad_edge_share, 0.9), "", ""});
  figures.push_back({"gate_depth_share_good_p01", quantile(depth_share, 0.01), "", ""});
  figures.push_back({"gate_depth_share_wrong_p90", quantile(bad_depth_share, 0.9), "", ""});
}

void runPerceptionBench(const Options& options, std::vector<Figure>& figures) {
  evaluateTracker(options, sim::Lighting{}, true, "", figures);
  sim::Lighting flat;
  flat.shading = sim::Shading::kFlat;
  evaluateTracker(options, flat, false, "_flat", figures);
}

}  // namespace evb::bench
