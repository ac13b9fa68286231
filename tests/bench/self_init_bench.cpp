// Self-initialisation figures (part of the perception suite): the robot's own hypotheses from the
// tray map of one depth frame, tracked and judged by the quality gate, on rendered tray views of
// every class: any yaw, a neighbour of another class beside it (1-4 cm away), parts near the
// image's edge, the camera 0.6-1.0 m above the tray looking down obliquely as from a view point.
// Success: accepted within 5 mm / 2 deg of the asked part. False accept: accepted as any other
// pose (wrong class, wrong part pose, or more than 5 mm / 2 deg off). EVB_BENCH_VERBOSE=1 prints
// every view; for a miss or a false accept also the map's blobs, the hypotheses' errors and where
// the tracker went, from the ground truth (scoring only).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "perception/self_initializer.h"
#include "perception/tracker.h"
#include "perception/tray_map.h"
#include "tests/bench/suites.h"
#include "tests/perception/tray_scene.h"

namespace evb::bench {
namespace {

using perception::test::flatPose;
using perception::test::PlacedPart;
using perception::test::TrayScene;

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct SelfInitView {
  perception::test::TrayView view;
  std::vector<PlacedPart> parts;  // first = the asked part
  bool whole_in_view = true;      // every init point and corner of the asked part in the image
};

// The asked part somewhere on the tray at any yaw, sometimes with a neighbour of another class
// beside it, the camera above and beside it; `near_edge` shifts the look-at point so that the
// part lies near or across the image's edge.
SelfInitView randomView(TrayScene& scene, const perception::ObjectModel& model,
                        const std::vector<const perception::ObjectModel*>& models,
                        std::mt19937_64& rng, bool with_neighbour, bool near_edge) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const sim::CameraIntrinsics K;
  for (int attempt = 0; attempt < 500; ++attempt) {
    SelfInitView out;
    const double yaw = 2.0 * M_PI * unit(rng);
    const Eigen::Vector2d at(-0.45 + 0.9 * unit(rng), -0.3 + 0.6 * unit(rng));
    out.parts.push_back({model.part_class, flatPose(at.x(), at.y(), TrayScene::kFloorZ, yaw)});
    if (with_neighbour) {
      // Another class beside the long side, 1-4 cm of floor between their boxes.
      const auto other_class = sim::kAllPartClasses[(static_cast<std::size_t>(model.part_class) +
                                                     1 + static_cast<std::size_t>(unit(rng) * 3)) %
                                                    4];
      const perception::ObjectModel& other = *models[static_cast<std::size_t>(other_class)];
      const double other_yaw = yaw + (unit(rng) < 0.5 ? 0.0 : 0.5 * M_PI);
      const Eigen::Vector2d other_extent = (other.bbox_max_O - other.bbox_min_O).head<2>();
      const double other_half_across =
          0.5 * (other_yaw == yaw ? other_extent.y() : other_extent.x());
      const double gap = 0.01 + 0.03 * unit(rng);
      const double side = unit(rng) < 0.5 ? -1.0 : 1.0;
      const double offset =
          side * (0.5 * (model.bbox_max_O.y() - model.bbox_min_O.y()) + gap + other_half_across);
      const Eigen::Vector2d across(-std::sin(yaw), std::cos(yaw));
      const Eigen::Vector2d p = at + offset * across;
      out.parts.push_back({other_class, flatPose(p.x(), p.y(), TrayScene::kFloorZ, other_yaw)});
    }
    bool on_tray = true;
    for (const PlacedPart& part : out.parts) {
      const Eigen::Vector3d c = part.X_WO.translation();
      on_tray = on_tray && std::abs(c.x()) + scene.radius(part.part_class) < 0.78 &&
                std::abs(c.y()) + scene.radius(part.part_class) < 0.58;
    }
    if (!on_tray) continue;
    const double height = 0.6 + 0.4 * unit(rng);
    const double azimuth = 2.0 * M_PI * unit(rng);
    const Eigen::Vector3d centre = out.parts[0].X_WO.translation();
    const Eigen::Vector3d eye = centre + Eigen::Vector3d(0.3 * height * std::cos(azimuth),
                                                         0.3 * height * std::sin(azimuth), height);
    Eigen::Vector3d look = centre;
    if (near_edge) {
      const double away = 2.0 * M_PI * unit(rng);
      look +=
          (0.25 + 0.2 * unit(rng)) * height * Eigen::Vector3d(std::cos(away), std::sin(away), 0);
    }
    const Eigen::Isometry3d X_WC = perception::test::lookAt(eye, look);
    const Eigen::Isometry3d X_CO = X_WC.inverse() * out.parts[0].X_WO;
    std::vector<Eigen::Vector3d> check;
    for (const auto& ip : model.init_points) check.push_back(ip.p_O);
    for (const auto& v : model.vertices_O) check.push_back(v);
    for (const auto& p : check) {
      const Eigen::Vector3d p_C = X_CO * p;
      const perception::ImagePoint q = perception::project(K, p_C);
      out.whole_in_view = out.whole_in_view && p_C.z() > 0.2 && q.u > 6 && q.v > 6 &&
                          q.u < K.width - 7 && q.v < K.height - 7;
    }
    if (!near_edge && !out.whole_in_view) continue;
    out.view = scene.render(out.parts, X_WC);
    return out;
  }
  throw std::runtime_error("self-init bench: no view fits");
}

}  // namespace

void runSelfInitBench(const Options& options, std::vector<Figure>& figures) {
  // Other view streams for checking that a change is not fitted to these views:
  // EVB_SELF_INIT_SEED (default 43) and EVB_SELF_INIT_VIEWS (per class).
  const char* seed_env = std::getenv("EVB_SELF_INIT_SEED");
  const char* views_env = std::getenv("EVB_SELF_INIT_VIEWS");
  const int views_per_class = views_env != nullptr ? std::atoi(views_env) : options.quick ? 8 : 60;
  perception::Tracker tracker(perception::defaultModelsDir(options.source_root));
  perception::SelfInitializer self_init(tracker);
  TrayScene scene(41, options.source_root);
  std::vector<const perception::ObjectModel*> models;
  for (const auto cls : sim::kAllPartClasses) models.push_back(&tracker.model(cls));
  std::mt19937_64 rng(seed_env != nullptr ? std::strtoull(seed_env, nullptr, 10) : 43);
  const perception::TrayFloor floor{Eigen::Vector2d::Zero(), {1.6, 1.2}, TrayScene::kFloorZ};
  constexpr double kMaxTransM = 0.005, kMaxRotRad = 2.0 * M_PI / 180.0;

  int whole = 0, succeeded = 0, accepted = 0, false_accepts = 0, edge_views = 0;
  int edge_accepted = 0;
  std::vector<double> trans_mm, rot_deg, ms;
  for (const auto cls : sim::kAllPartClasses) {
    const perception::ObjectModel& model = tracker.model(cls);
    for (int i = 0; i < views_per_class; ++i) {
      const bool with_neighbour = i % 2 == 1;
      const bool near_edge = i % 4 == 3;
      const SelfInitView v = randomView(scene, model, models, rng, with_neighbour, near_edge);
      perception::TrayMap map(floor);
      map.integrate(v.view.frame.depth_m, v.view.frame.intrinsics, v.view.X_WC);
      const perception::SelfInitResult r =
          self_init.initialise(v.view.frame, v.view.X_WC, map, cls);
      ms.push_back(r.elapsed_ms);
      const bool verbose = std::getenv("EVB_BENCH_VERBOSE") != nullptr;
      // Scoring only: the map's blobs, the parts and the hypotheses' errors to the asked part.
      const auto describe = [&] {
        for (const auto& b : map.blobs()) {
          std::fprintf(
              stderr,
              "    blob at %.3f %.3f %.0f x %.0f mm (max %.0f x %.0f) top %.1f mm yaw %.0f "
              "%s\n",
              b.center_W.x(), b.center_W.y(), 1e3 * b.length_m, 1e3 * b.width_m,
              1e3 * b.max_length_m, 1e3 * b.max_width_m, 1e3 * b.top_height_m,
              b.yaw_rad * 180 / M_PI, perception::blobMayHold(b, model, models) ? "may hold" : "");
        }
        for (const auto& part : v.parts) {
          std::fprintf(stderr, "    part %s at %.3f %.3f yaw %.1f\n",
                       std::string(sim::toString(part.part_class)).c_str(), part.X_WO(0, 3),
                       part.X_WO(1, 3), std::atan2(part.X_WO(1, 0), part.X_WO(0, 0)) * 180 / M_PI);
        }
        for (const auto& h : self_init.hypotheses(map, cls)) {
          const auto e = perception::poseError(model, h.X_WO, v.parts[0].X_WO);
          std::fprintf(stderr,
                       "    hyp at %.3f %.3f yaw %.1f agree %.3f seen %.2f continued %d: %.1f mm "
                       "%.1f deg\n",
                       h.X_WO(0, 3), h.X_WO(1, 3),
                       std::atan2(h.X_WO(1, 0), h.X_WO(0, 0)) * 180 / M_PI, h.map_agreement,
                       h.observed_share, h.continued_sides, 1e3 * e[0], e[1] * 180 / M_PI);
        }
        if (r.tracked > 0) {
          // The tracked pose's offset in the true part's frame (over the model's symmetries).
          const Eigen::Isometry3d X_WO_tracked = v.view.X_WC * r.track.X_CO;
          for (const auto& S : model.symmetries) {
            const Eigen::Vector3d d = (v.parts[0].X_WO * S).inverse() * X_WO_tracked.translation();
            std::fprintf(stderr, "    tracked offset in the part's frame: %.1f %.1f %.1f mm\n",
                         1e3 * d.x(), 1e3 * d.y(), 1e3 * d.z());
          }
          for (std::size_t k = 1; k < v.parts.size(); ++k) {
            const Eigen::Vector3d d = v.parts[0].X_WO.inverse() * v.parts[k].X_WO.translation();
            std::fprintf(stderr, "    neighbour in the part's frame: %.0f %.0f mm\n", 1e3 * d.x(),
                         1e3 * d.y());
          }
        }
        const auto& t = r.track;
        std::fprintf(stderr,
                     "    track: proj %.1f deg edges %d/%d (%.2f) depth %.2f click %.1f px %s\n",
                     t.projection_error_deg, t.valid_edges, t.total_edges, t.valid_edge_share,
                     t.depth_inlier_share, t.click_residual_px, t.reason.c_str());
      };
      if (verbose && !r.accepted) {
        // Scoring only: how near the map's best hypothesis came to the truth, and its rank.
        const auto hyps = self_init.hypotheses(map, cls);
        double best_mm = 1e9, best_deg = 1e9;
        int best_rank = -1;
        for (std::size_t k = 0; k < hyps.size(); ++k) {
          const auto e = perception::poseError(model, hyps[k].X_WO, v.parts[0].X_WO);
          if (e[0] + 0.1 * e[1] < 1e-3 * best_mm + 0.1 * best_deg * M_PI / 180.0) {
            best_mm = 1e3 * e[0];
            best_deg = e[1] * 180.0 / M_PI;
            best_rank = static_cast<int>(k);
          }
        }
        std::fprintf(
            stderr,
            "%-15s MISS%s%s yaw %.0f nearest hyp #%d %.1f mm %.1f deg; %d hyp %d tracked "
            "%s\n",
            std::string(sim::toString(cls)).c_str(), v.whole_in_view ? "" : " (edge)",
            with_neighbour ? " (neighbour)" : "",
            std::fmod(std::atan2(v.parts[0].X_WO(1, 0), v.parts[0].X_WO(0, 0)) * 180 / M_PI + 360.0,
                      360.0),
            best_rank, best_mm, best_deg, r.hypotheses, r.tracked, r.reason.c_str());
        describe();
      }
      if (v.whole_in_view)
        ++whole;
      else
        ++edge_views;
      if (!r.accepted) continue;
      ++accepted;
      if (!v.whole_in_view) ++edge_accepted;
      // The error to the nearest part of the asked class in the scene (the neighbour may be one).
      std::array<double, 2> error{1e9, 1e9};
      for (const PlacedPart& part : v.parts) {
        if (part.part_class != cls) continue;
        const auto e = perception::poseError(model, r.X_WO, part.X_WO);
        if (e[0] < error[0]) error = e;
      }
      const bool right = error[0] <= kMaxTransM && error[1] <= kMaxRotRad;
      if (!right) ++false_accepts;
      if (right && v.whole_in_view) {
        ++succeeded;
        trans_mm.push_back(1e3 * error[0]);
        rot_deg.push_back(error[1] * 180.0 / M_PI);
      }
      if (verbose) {
        std::fprintf(stderr,
                     "%-15s %s%s%s err %.2f mm %.2f deg edge depth %.2f (%d) %d hyp %d tracked "
                     "%.1f ms %s\n",
                     std::string(sim::toString(cls)).c_str(), right ? "ok " : "WRONG",
                     v.whole_in_view ? "" : " (edge)", with_neighbour ? " (neighbour)" : "",
                     1e3 * error[0], error[1] * 180 / M_PI, r.edge_depth.worst_share,
                     r.edge_depth.edges, r.hypotheses, r.tracked, r.elapsed_ms, r.reason.c_str());
        if (!right) describe();
      }
    }
  }
  const double n = static_cast<double>(whole);
  figures.push_back({"self_init_success_rate", n > 0 ? succeeded / n : 0.0, "", ">= 0.99"});
  figures.push_back({"self_init_false_accept_rate",
                     accepted > 0 ? static_cast<double>(false_accepts) / accepted : 0.0, "",
                     "0.0"});
  figures.push_back({"self_init_edge_views_accepted_share",
                     edge_views > 0 ? static_cast<double>(edge_accepted) / edge_views : 0.0, "",
                     ""});
  figures.push_back({"self_init_trans_err_mm_median", median(trans_mm), "mm", "<= 1.0"});
  figures.push_back({"self_init_rot_err_deg_median", median(rot_deg), "deg", "<= 0.3"});
  figures.push_back({"self_init_ms_median", median(ms), "ms", "<= 50"});
  figures.push_back({"self_init_views", static_cast<double>(whole + edge_views), "", ""});
}

}  // namespace evb::bench
