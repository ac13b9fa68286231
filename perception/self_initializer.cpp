// Self-initialisation of the tracker from the tray map: hypotheses from blob rectangles, checked
// against the map's heights, then tracked and judged by the quality gate.
#include "perception/self_initializer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

namespace evb::perception {
namespace {

bool insideXy(const std::vector<Eigen::Vector3d>& polygon, const Eigen::Vector2d& q) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d a = polygon[i].head<2>(), b = polygon[j].head<2>();
    if ((a.y() > q.y()) != (b.y() > q.y()) &&
        q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

Eigen::Isometry3d flatPose(const Eigen::Vector2d& p_W, double floor_z, double yaw,
                           const Eigen::Vector2d& centre_O) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector2d origin =
      p_W - X.linear().topLeftCorner<2, 2>() * centre_O;  // the rectangle's centre is the bbox's
  X.translation() = Eigen::Vector3d(origin.x(), origin.y(), floor_z);
  return X;
}

// How well a tracked pose fits, among those that passed the gate.
double fitQuality(const TrackResult& r) {
  return r.valid_edge_share + std::max(0.0, r.depth_inlier_share) - r.projection_error_deg / 90.0;
}

}  // namespace

SelfInitializer::SelfInitializer(Tracker& tracker, SelfInitConfig config)
    : tracker_(tracker), config_(config) {
  for (const sim::PartClass part_class : sim::kAllPartClasses) {
    const ObjectModel& model = tracker_.model(part_class);
    // The model's top seen from above: the highest upward face over each point of its box.
    std::vector<FootprintSample> samples;
    const double step = config_.footprint_step_m;
    for (double x = model.bbox_min_O.x() + 0.5 * step; x < model.bbox_max_O.x(); x += step) {
      for (double y = model.bbox_min_O.y() + 0.5 * step; y < model.bbox_max_O.y(); y += step) {
        double top = -1.0;
        for (const ModelFace& face : model.faces) {
          if (face.normal_O.z() < 0.9) continue;
          if (insideXy(face.vertices, {x, y})) top = std::max(top, face.vertices.front().z());
        }
        if (top > 0.0) samples.push_back({{x, y}, top - model.bbox_min_O.z()});
      }
    }
    footprints_.push_back(std::move(samples));
  }
}

double SelfInitializer::support(const TrayMap& map, const std::vector<FootprintSample>& samples,
                                const Eigen::Isometry3d& X_WO, double* observed_share) const {
  // Taller features weigh more: a bracket's leg is a thin line of its footprint but tells its
  // side.
  double agree = 0.0, seen = 0.0;
  int observed = 0;
  for (const FootprintSample& s : samples) {
    const Eigen::Vector3d p_W = X_WO * Eigen::Vector3d(s.p_O.x(), s.p_O.y(), 0.0);
    const std::optional<double> h = map.heightAt(p_W.head<2>());
    if (!h) continue;
    ++observed;
    const double weight = s.height_m + 0.01;
    seen += weight;
    if (*h >= config_.low_share * s.height_m &&
        *h <= config_.high_share * s.height_m + config_.high_margin_m) {
      agree += weight;
    }
  }
  *observed_share = samples.empty() ? 0.0 : static_cast<double>(observed) / samples.size();
  return seen > 0.0 ? agree / seen : 0.0;
}

int SelfInitializer::continuedSides(const TrayMap& map, sim::PartClass part_class,
                                    const Eigen::Isometry3d& X_WO) const {
  const ObjectModel& model = tracker_.model(part_class);
  const Eigen::Vector2d lo = model.bbox_min_O.head<2>(), hi = model.bbox_max_O.head<2>();
  const double d = config_.ring_offset_m, step = config_.footprint_step_m;
  constexpr double kStandingM = 0.0015;  // the tray map's occupied height
  int continued = 0;
  for (int side = 0; side < 4; ++side) {
    const bool along_x = side < 2;  // sides at y = lo/hi run along x
    const double from = along_x ? lo.x() : lo.y(), to = along_x ? hi.x() : hi.y();
    const double margin = 0.1 * (to - from);
    int observed = 0, standing = 0;
    for (double t = from + margin; t <= to - margin + 1e-9; t += step) {
      const Eigen::Vector2d p_O = along_x ? Eigen::Vector2d(t, side == 0 ? lo.y() - d : hi.y() + d)
                                          : Eigen::Vector2d(side == 2 ? lo.x() - d : hi.x() + d, t);
      const Eigen::Vector3d p_W = X_WO * Eigen::Vector3d(p_O.x(), p_O.y(), 0.0);
      const std::optional<double> h = map.heightAt(p_W.head<2>());
      if (!h) continue;
      ++observed;
      standing += *h > kStandingM ? 1 : 0;
    }
    if (observed > 0 && standing > config_.continued_share * observed) ++continued;
  }
  return continued;
}

std::vector<PoseHypothesis> SelfInitializer::hypotheses(const TrayMap& map,
                                                        sim::PartClass part_class) const {
  const ObjectModel& model = tracker_.model(part_class);
  std::vector<const ObjectModel*> others;
  for (const sim::PartClass other : sim::kAllPartClasses) others.push_back(&tracker_.model(other));
  const auto& samples = footprints_[static_cast<std::size_t>(part_class)];
  const Eigen::Vector2d extent = (model.bbox_max_O - model.bbox_min_O).head<2>();
  const Eigen::Vector2d centre_O = 0.5 * (model.bbox_max_O + model.bbox_min_O).head<2>();
  const bool half_turn_symmetric = model.symmetries.size() > 1;
  constexpr double kSizeTolerance = 0.03;  // as blobMayHold's

  std::vector<PoseHypothesis> kept;
  const auto consider = [&](const Eigen::Vector2d& centre_W, double yaw, int max_continued) {
    PoseHypothesis h;
    h.X_WO = flatPose(centre_W, map.floor().floor_z_m, yaw, centre_O);
    h.map_agreement = support(map, samples, h.X_WO, &h.observed_share);
    if (h.observed_share < config_.min_observed_share ||
        h.map_agreement < config_.min_map_agreement) {
      return;
    }
    h.continued_sides = continuedSides(map, part_class, h.X_WO);
    if (h.continued_sides > max_continued) return;
    for (PoseHypothesis& other : kept) {
      const auto error = poseError(model, h.X_WO, other.X_WO);
      if (error[0] < config_.same_translation_m && error[1] < config_.same_rotation_rad) {
        // Agreement differs by a few samples between nearby poses: only a clearly better one
        // replaces the first (the rectangle's centre comes before its corners).
        if (h.map_agreement > other.map_agreement + config_.ambiguity_margin) other = h;
        return;
      }
    }
    kept.push_back(h);
  };

  for (const TrayBlob& blob : map.blobs()) {
    if (!blobMayHold(blob, model, others)) continue;
    // A blob of unbounded extent may be a bigger part of another class cut by the image's edge:
    // only a hypothesis with nothing standing beyond any side is this part.
    const bool unbounded = std::isinf(blob.max_length_m) || std::isinf(blob.max_width_m);
    const int max_continued = unbounded ? 0 : config_.max_continued_sides;
    const Eigen::Vector2d axis(std::cos(blob.yaw_rad), std::sin(blob.yaw_rad));
    const Eigen::Vector2d across(-axis.y(), axis.x());
    // The model's long side along the blob's long side; across it too when the blob is wide
    // enough to hold the part turned (touching parts merged into one blob).
    for (const double turn : {0.0, 0.5 * M_PI}) {
      const double along_m = turn == 0.0 ? extent.x() : extent.y();
      const double across_m = turn == 0.0 ? extent.y() : extent.x();
      if (turn != 0.0 && blob.width_m < extent.x() - kSizeTolerance) continue;
      std::vector<Eigen::Vector2d> centres{blob.center_W};
      for (const double sa : {-1.0, 1.0}) {
        for (const double sc : {-1.0, 1.0}) {
          centres.push_back(blob.center_W + sa * 0.5 * (blob.length_m - along_m) * axis +
                            sc * 0.5 * (blob.width_m - across_m) * across);
        }
      }
      for (const Eigen::Vector2d& centre : centres) {
        consider(centre, blob.yaw_rad + turn, max_continued);
        if (!half_turn_symmetric) consider(centre, blob.yaw_rad + turn + M_PI, max_continued);
      }
    }
  }
  std::stable_sort(kept.begin(), kept.end(), [](const PoseHypothesis& a, const PoseHypothesis& b) {
    return a.map_agreement > b.map_agreement;
  });
  return kept;
}

std::vector<std::size_t> SelfInitializer::maskClutter(
    const sim::RgbdFrame& frame, const Eigen::Isometry3d& X_WC, const TrayMap& map,
    const std::vector<int>& regions, const ObjectModel& model, const Eigen::Isometry3d& X_WO) {
  const sim::CameraIntrinsics& K = frame.intrinsics;
  std::vector<std::size_t> painted;
  if (frame.depth_m.size() != static_cast<std::size_t>(K.width) * K.height) return painted;
  const Eigen::Vector2d lo = model.bbox_min_O.head<2>(), hi = model.bbox_max_O.head<2>();
  const Eigen::Vector2d centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  // Only what lies within reach of the moving edges matters: the footprint grown by 4 cm.
  constexpr double kReachM = 0.04;
  const double floor_z = map.floor().floor_z_m;
  const double top = model.bbox_max_O.z() - model.bbox_min_O.z();
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  double u_lo = K.width, v_lo = K.height, u_hi = 0.0, v_hi = 0.0;
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      for (const double z : {0.0, top}) {
        const Eigen::Vector2d c_O =
            centre + Eigen::Vector2d(sx * (half.x() + kReachM), sy * (half.y() + kReachM));
        Eigen::Vector3d p_W = X_WO * Eigen::Vector3d(c_O.x(), c_O.y(), 0.0);
        p_W.z() = floor_z + z;
        const Eigen::Vector3d p_C = X_CW * p_W;
        if (p_C.z() <= 0.05) return painted;
        const ImagePoint q = project(K, p_C);
        u_lo = std::min(u_lo, q.u);
        v_lo = std::min(v_lo, q.v);
        u_hi = std::max(u_hi, q.u);
        v_hi = std::max(v_hi, q.v);
      }
    }
  }
  const int u0 = std::clamp(static_cast<int>(u_lo), 0, K.width);
  const int v0 = std::clamp(static_cast<int>(v_lo), 0, K.height);
  const int u1 = std::clamp(static_cast<int>(u_hi) + 1, 0, K.width);
  const int v1 = std::clamp(static_cast<int>(v_hi) + 1, 0, K.height);
  // Only regions of the map apart from the hypothesis's own are painted: painting the rest of a
  // region the footprint lies in would draw an outline of the hypothesis's size where there is
  // none (a plate B's inside a plate A). Touching parts stay as they are.
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  const double cell = map.cellSize();
  std::vector<int> own;
  for (double x = lo.x() + 0.5 * cell; x < hi.x(); x += cell) {
    for (double y = lo.y() + 0.5 * cell; y < hi.y(); y += cell) {
      const Eigen::Vector3d p_W = X_WO * Eigen::Vector3d(x, y, 0.0);
      const int c = map.cellIndex(p_W.head<2>());
      if (c >= 0 && regions[static_cast<std::size_t>(c)] > 0) {
        own.push_back(regions[static_cast<std::size_t>(c)]);
      }
    }
  }
  std::sort(own.begin(), own.end());
  own.erase(std::unique(own.begin(), own.end()), own.end());
  // A cell at a neighbour's outline can read as floor while some of its pixels see the
  // neighbour: a cell next to one of a foreign region counts as that region's.
  const auto foreign = [&](const Eigen::Vector2d& p) {
    bool any = false;
    for (const Eigen::Vector2d& d :
         {Eigen::Vector2d(0, 0), Eigen::Vector2d(cell, 0), Eigen::Vector2d(-cell, 0),
          Eigen::Vector2d(0, cell), Eigen::Vector2d(0, -cell)}) {
      const int c = map.cellIndex(p + d);
      if (c < 0) continue;
      const int region = regions[static_cast<std::size_t>(c)];
      if (region == 0) continue;
      if (std::binary_search(own.begin(), own.end(), region)) return false;
      any = true;
    }
    return any;
  };
  const Eigen::Matrix3d R = X_WC.linear();
  const Eigen::Vector3d t = X_WC.translation();
  double floor_rgb[3] = {0.0, 0.0, 0.0};
  int floor_pixels = 0;
  for (int v = v0; v < v1; ++v) {
    for (int u = u0; u < u1; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * K.width + u;
      const float d = frame.depth_m[i];
      if (!(d > 0.0F)) continue;
      const Eigen::Vector3d p_W =
          R * Eigen::Vector3d((u - K.cx) / K.fx * d, (v - K.cy) / K.fy * d, d) + t;
      const Eigen::Vector3d p_O = X_OW * p_W;
      const double dx = std::max(0.0, std::abs(p_O.x() - centre.x()) - half.x());
      const double dy = std::max(0.0, std::abs(p_O.y() - centre.y()) - half.y());
      if (std::hypot(dx, dy) <= config_.clutter_margin_m) continue;
      if (foreign(p_W.head<2>())) {
        painted.push_back(i);
      } else if (std::abs(p_W.z() - floor_z) < config_.standing_m) {
        for (int c = 0; c < 3; ++c) floor_rgb[c] += frame.rgb[3 * i + c];
        ++floor_pixels;
      }
    }
  }
  if (floor_pixels == 0) {
    painted.clear();
    return painted;
  }
  for (const std::size_t i : painted) {
    for (int c = 0; c < 3; ++c) {
      scratch_.rgb[3 * i + c] = static_cast<std::uint8_t>(std::lround(floor_rgb[c] / floor_pixels));
    }
  }
  return painted;
}

// A part the tray map shows standing on the floor lies flat on it: the tracker's small tilt and
// height errors (a thin bracket's leg rocks it by about a degree) are taken out, and a pose that
// does not lie flat is not this part.
void SelfInitializer::lieFlat(TrackResult& track, const Eigen::Isometry3d& X_WC,
                              double floor_z_m) const {
  const Eigen::Isometry3d X_WO = X_WC * track.X_CO;
  const double tilt = std::acos(std::clamp(X_WO.linear()(2, 2), -1.0, 1.0));
  const double height = X_WO.translation().z() - floor_z_m;
  if (tilt > config_.max_tilt_rad || std::abs(height) > config_.max_floor_offset_m) {
    track.verdict = Verdict::kRejected;
    track.reason = "the tracked pose does not lie flat on the tray floor (tilted " +
                   std::to_string(tilt * 180.0 / M_PI) + " deg, " + std::to_string(1e3 * height) +
                   " mm above it)";
    return;
  }
  const Eigen::Vector3d x = X_WO.linear().col(0);
  Eigen::Isometry3d flat = Eigen::Isometry3d::Identity();
  flat.linear() =
      Eigen::AngleAxisd(std::atan2(x.y(), x.x()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  flat.translation() = Eigen::Vector3d(X_WO.translation().x(), X_WO.translation().y(), floor_z_m);
  track.X_CO = X_WC.inverse() * flat;
}

bool isSetAside(const std::vector<Eigen::Vector2d>& set_aside, const Eigen::Vector2d& p_W,
                double radius_m) {
  return std::any_of(set_aside.begin(), set_aside.end(),
                     [&](const Eigen::Vector2d& p) { return (p - p_W).norm() <= radius_m; });
}

SelfInitResult SelfInitializer::initialise(const sim::RgbdFrame& frame,
                                           const Eigen::Isometry3d& X_WC_estimate,
                                           const TrayMap& map, sim::PartClass part_class,
                                           const std::vector<Eigen::Vector2d>& set_aside) {
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  SelfInitResult result;
  const ObjectModel& model = tracker_.model(part_class);
  const sim::CameraIntrinsics& K = frame.intrinsics;
  const std::vector<PoseHypothesis> candidates = hypotheses(map, part_class);
  scratch_ = frame;
  const std::vector<int> regions = map.regionLabels();
  result.hypotheses = static_cast<int>(candidates.size());
  const Eigen::Isometry3d X_CW = X_WC_estimate.inverse();
  bool have_track = false;
  double accepted_agreement = 0.0, best_quality = -1e9;
  int outside = 0, aside = 0;
  for (const PoseHypothesis& hypothesis : candidates) {
    if (result.tracked >= config_.max_tracked) break;
    if (isSetAside(set_aside, hypothesis.X_WO.translation().head<2>(),
                   config_.set_aside_radius_m)) {
      ++aside;
      continue;
    }
    if (result.accepted &&
        hypothesis.map_agreement < accepted_agreement - config_.ambiguity_margin) {
      break;
    }
    // The init points as a person would click them, from the hypothesis: the tracker starts
    // from exactly this pose.
    const Eigen::Isometry3d X_CO = X_CW * hypothesis.X_WO;
    std::vector<ImagePoint> points;
    bool whole = true;
    for (const InitPoint& init : model.init_points) {
      const Eigen::Vector3d p_C = X_CO * init.p_O;
      const ImagePoint q = project(K, p_C);
      whole = whole && p_C.z() > 0.05 && q.u >= config_.image_margin_px &&
              q.v >= config_.image_margin_px && q.u <= K.width - 1 - config_.image_margin_px &&
              q.v <= K.height - 1 - config_.image_margin_px;
      points.push_back(q);
    }
    if (!whole) {
      ++outside;
      result.cut_by_edge.push_back(hypothesis.X_WO);
      continue;
    }
    // Seen from straight above, a module's top corner and the bottom corner below it project onto
    // one pixel, which the tracker refuses as a point clicked twice: such a point moves 1 px
    // aside, half a click's error.
    constexpr double kMinSeparationPx = 1.0;
    for (std::size_t j = 1; j < points.size(); ++j) {
      for (std::size_t i = 0; i < j; ++i) {
        const double du = points[j].u - points[i].u, dv = points[j].v - points[i].v;
        const double d = std::hypot(du, dv);
        if (d >= kMinSeparationPx) continue;
        points[j].u = points[i].u + (d > 1e-9 ? du / d : 1.0) * kMinSeparationPx;
        points[j].v = points[i].v + (d > 1e-9 ? dv / d : 0.0) * kMinSeparationPx;
      }
    }
    const std::vector<std::size_t> painted =
        maskClutter(frame, X_WC_estimate, map, regions, model, hypothesis.X_WO);
    TrackResult track = tracker_.track(scratch_, part_class, points);
    for (const std::size_t i : painted) {
      for (int c = 0; c < 3; ++c) scratch_.rgb[3 * i + c] = frame.rgb[3 * i + c];
    }
    ++result.tracked;
    if (track.accepted()) lieFlat(track, X_WC_estimate, map.floor().floor_z_m);
    EdgeDepthAgreement edge_depth;
    if (track.accepted()) {
      edge_depth = tracker_.edgeDepthAgreement(frame, part_class, track.X_CO);
      if (edge_depth.worst_share < config_.min_edge_depth_share) {
        track.verdict = Verdict::kRejected;
        track.reason = "the model's outline does not match the depth image (an edge agrees on " +
                       std::to_string(edge_depth.worst_share) + " of its points, need " +
                       std::to_string(config_.min_edge_depth_share) + ")";
      }
    }
    if (track.accepted()) {
      const double quality = fitQuality(track);
      if (!result.accepted || quality > best_quality) {
        result.track = std::move(track);
        result.edge_depth = edge_depth;
        best_quality = quality;
        if (!result.accepted) accepted_agreement = hypothesis.map_agreement;
        result.accepted = true;
      }
    } else if (!result.accepted &&
               (!have_track || track.valid_edge_share > result.track.valid_edge_share)) {
      result.track = std::move(track);
      result.edge_depth = edge_depth;
    }
    have_track = true;
  }
  const std::string class_name(sim::toString(part_class));
  if (result.accepted) {
    result.X_WO = objectPoseInWorld(X_WC_estimate, result.track.X_CO);
  } else if (candidates.empty()) {
    result.reason = "the tray map shows nothing of a " + class_name + "'s size and height";
  } else if (aside == static_cast<int>(candidates.size())) {
    result.reason = "the tray map shows only " + class_name + "s given up before";
  } else if (result.tracked == 0) {
    result.reason = "no " + class_name + " hypothesis lies whole in the image (" +
                    std::to_string(outside) + " cut by its edge)";
  } else {
    result.reason = "no " + class_name + " hypothesis passed the quality gate (" +
                    std::to_string(result.tracked) + " tried; best: " + result.track.reason + ")";
  }
  result.elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  result.cpu_ms = 1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  return result;
}

}  // namespace evb::perception
