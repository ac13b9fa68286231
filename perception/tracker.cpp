// The ViSP model-based tracker behind perception::Tracker (pimpl: ViSP stays out of the header).
#include "perception/tracker.h"

#include <omp.h>
#include <spdlog/spdlog.h>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImageConvert.h>
#include <visp3/core/vpImagePoint.h>
#include <visp3/core/vpPoint.h>
#include <visp3/mbt/vpMbGenericTracker.h>
#include <visp3/mbt/vpMbtDistanceLine.h>
#include <visp3/me/vpMe.h>
#include <visp3/me/vpMeSite.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <list>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <streambuf>

#include "perception/perception_error.h"

namespace evb::perception {
namespace {

// Clicks closer than this are one point clicked twice. Distinct corners can project within a
// pixel or two of each other (a module's bottom corner right below its top corner, seen from
// above), so only near-identical clicks count as duplicates.
constexpr double kMinClickSeparationPx = 0.5;

std::shared_ptr<spdlog::logger> logger() {
  static auto log = [] {
    auto existing = spdlog::get("perception");
    return existing ? existing : spdlog::default_logger()->clone("perception");
  }();
  return log;
}

// A stream buffer that drops everything: ViSP's loadModel prints to std::cout even when quiet.
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return c; }
};

vpHomogeneousMatrix toVisp(const Eigen::Isometry3d& X) {
  vpHomogeneousMatrix M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M[r][c] = X.linear()(r, c);
    M[r][3] = X.translation()(r);
  }
  return M;
}

Eigen::Isometry3d fromVisp(const vpHomogeneousMatrix& M) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = M[r][c];
    X.translation()(r) = M[r][3];
  }
  return X;
}

// A point sampled on a model face, away from its edges, for the depth consistency check.
struct SurfaceSample {
  Eigen::Vector3d p_O;
  Eigen::Vector3d n_O;
};

// 2D coordinates of a face's vertices in its own plane.
struct FaceFrame {
  Eigen::Vector3d origin, e1, e2, normal;
  std::vector<Eigen::Vector2d> polygon;
};

FaceFrame faceFrame(const ModelFace& face) {
  FaceFrame f;
  f.origin = face.vertices.front();
  f.normal = face.normal_O;
  f.e1 = (face.vertices[1] - face.vertices[0]).normalized();
  f.e2 = f.normal.cross(f.e1);
  for (const auto& v : face.vertices) {
    f.polygon.emplace_back((v - f.origin).dot(f.e1), (v - f.origin).dot(f.e2));
  }
  return f;
}

bool insidePolygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) &&
        q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

double distanceToBoundary(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d ab = poly[i] - poly[j];
    const double t = std::clamp((q - poly[j]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (poly[j] + t * ab - q).norm());
  }
  return best;
}

std::vector<SurfaceSample> sampleSurface(const ObjectModel& model) {
  constexpr double kInset = 0.004;  // pixels at silhouettes see the background: stay inside
  std::vector<SurfaceSample> samples;
  for (const auto& face : model.faces) {
    const FaceFrame f = faceFrame(face);
    Eigen::Vector2d lo = f.polygon.front(), hi = f.polygon.front();
    for (const auto& q : f.polygon) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const double area = (hi - lo).prod();
    const double step = std::max(0.005, std::sqrt(area / 150.0));
    for (double x = lo.x() + 0.5 * step; x < hi.x(); x += step) {
      for (double y = lo.y() + 0.5 * step; y < hi.y(); y += step) {
        const Eigen::Vector2d q(x, y);
        if (!insidePolygon(f.polygon, q) || distanceToBoundary(f.polygon, q) < kInset) continue;
        samples.push_back({f.origin + x * f.e1 + y * f.e2, f.normal});
      }
    }
  }
  return samples;
}

// Points on the model's faces along each face edge, at several distances inside it: a pose
// shifted across the edge by more than the largest puts all of them off the part.
struct EdgeBandSample {
  Eigen::Vector3d p_O;
  Eigen::Vector3d n_O;
  int band;            // one per face edge, or per narrow face
  bool ridge = false;  // on a narrow face's centre line: judged within kRidgeSearchM
};

constexpr double kBandInsetsM[] = {0.0015, 0.0025, 0.0035, 0.0045};
constexpr double kBandStepM = 0.005;
// A face narrower than two of the largest insets (a bracket leg's 4 mm top) has no bands; its
// centre line must be found in the depth image within this much of where the model puts it: a
// right pose's few millimetres of error pass, a pose beside the ridge does not.
constexpr double kRidgeSearchM = 0.003;
constexpr double kMinRidgeLengthM = 0.03;

// Whether the model's face across the edge a-b of `face` rises above it (a bracket's fold between
// its base and its leg): next to such an edge the other face hides the band from most views and
// a millimetre of pose error puts its pixels on that face.
bool concaveEdge(const ObjectModel& model, const ModelFace& face, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b) {
  constexpr double kSame = 1e-6;
  for (const ModelFace& other : model.faces) {
    if (&other == &face) continue;
    bool has_a = false, has_b = false;
    for (const Eigen::Vector3d& v : other.vertices) {
      has_a = has_a || (v - a).norm() < kSame;
      has_b = has_b || (v - b).norm() < kSame;
    }
    if (!has_a || !has_b) continue;
    for (const Eigen::Vector3d& v : other.vertices) {
      if ((v - a).dot(face.normal_O) > kSame) return true;
    }
  }
  return false;
}

std::vector<EdgeBandSample> sampleEdgeBands(const ObjectModel& model, const ModelFace& face,
                                            int& next_band) {
  const FaceFrame f = faceFrame(face);
  std::vector<EdgeBandSample> samples;
  const std::size_t n = f.polygon.size();
  double signed_area = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = f.polygon[i];
    const Eigen::Vector2d& b = f.polygon[(i + 1) % n];
    signed_area += a.x() * b.y() - b.x() * a.y();
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = f.polygon[i], b = f.polygon[(i + 1) % n];
    const double length = (b - a).norm();
    if (length < 1e-9) continue;
    if (concaveEdge(model, face, face.vertices[i], face.vertices[(i + 1) % n])) continue;
    const Eigen::Vector2d along = (b - a) / length;
    // Inward: to the left of a counter-clockwise polygon's edge.
    const Eigen::Vector2d inward = signed_area > 0.0 ? Eigen::Vector2d(-along.y(), along.x())
                                                     : Eigen::Vector2d(along.y(), -along.x());
    std::vector<EdgeBandSample> band;
    // Only faces wide enough for every inset: a narrow face (a bracket leg's top) tells less
    // about a shift than it costs on a right pose.
    bool every_inset = true;
    for (const double inset : kBandInsetsM) {
      bool any = false;
      for (double t = inset + kBandStepM; t < length - inset - kBandStepM + 1e-9; t += kBandStepM) {
        const Eigen::Vector2d q = a + t * along + inset * inward;
        if (!insidePolygon(f.polygon, q)) continue;
        // This edge must be the nearest: corners and other edges have their own bands.
        if (distanceToBoundary(f.polygon, q) < inset - 1e-6) continue;
        double to_others = std::numeric_limits<double>::infinity();
        for (std::size_t j = 0; j < n; ++j) {
          if (j == i) continue;
          const Eigen::Vector2d& e0 = f.polygon[j];
          const Eigen::Vector2d ab = f.polygon[(j + 1) % n] - e0;
          const double s = std::clamp((q - e0).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
          to_others = std::min(to_others, (e0 + s * ab - q).norm());
        }
        // 9 mm clear of the other edges: no band point sits in a corner, where a shift along
        // this edge would also move it off the part.
        if (to_others < 2.0 * kBandInsetsM[std::size(kBandInsetsM) - 1]) continue;
        band.push_back({f.origin + q.x() * f.e1 + q.y() * f.e2, f.normal, next_band});
        any = true;
      }
      every_inset = every_inset && any;
    }
    if (!every_inset) continue;
    samples.insert(samples.end(), band.begin(), band.end());
    ++next_band;
  }
  // A narrow rectangular face: its centre line along its long side.
  const double narrow = 2.0 * kBandInsetsM[std::size(kBandInsetsM) - 1];
  if (n == 4) {
    const Eigen::Vector2d side_a = f.polygon[1] - f.polygon[0];
    const Eigen::Vector2d side_b = f.polygon[2] - f.polygon[1];
    const bool a_long = side_a.norm() >= side_b.norm();
    const Eigen::Vector2d along = a_long ? side_a : side_b;
    const Eigen::Vector2d across = a_long ? side_b : side_a;
    const bool rectangle =
        std::abs(side_a.dot(side_b)) < 1e-9 * side_a.norm() * side_b.norm() + 1e-12;
    if (rectangle && across.norm() < narrow && along.norm() >= kMinRidgeLengthM) {
      // The midpoint of a short side.
      const Eigen::Vector2d start = a_long ? Eigen::Vector2d(f.polygon[0] + 0.5 * side_b)
                                           : Eigen::Vector2d(f.polygon[1] - 0.5 * side_a);
      const Eigen::Vector2d dir = along.normalized();
      const double inset = kBandInsetsM[std::size(kBandInsetsM) - 1];
      for (double t = inset; t <= along.norm() - inset + 1e-9; t += kBandStepM) {
        const Eigen::Vector2d q = start + t * dir;
        samples.push_back({f.origin + q.x() * f.e1 + q.y() * f.e2, f.normal, next_band, true});
      }
      ++next_band;
    }
  }
  return samples;
}

}  // namespace

std::string_view toString(Verdict verdict) {
  switch (verdict) {
    case Verdict::kAccepted:
      return "accepted";
    case Verdict::kRejected:
      return "rejected";
    case Verdict::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

std::array<double, 2> poseError(const ObjectModel& model, const Eigen::Isometry3d& X_AO_estimated,
                                const Eigen::Isometry3d& X_AO_true) {
  std::array<double, 2> best = {std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::infinity()};
  for (const auto& S : model.symmetries) {
    const Eigen::Isometry3d X_true = X_AO_true * S;
    const double dt = (X_AO_estimated.translation() - X_true.translation()).norm();
    const double dr =
        Eigen::AngleAxisd(X_AO_estimated.linear().transpose() * X_true.linear()).angle();
    if (dt + 0.1 * dr < best[0] + 0.1 * best[1]) best = {dt, dr};
  }
  return best;
}

struct Tracker::Impl {
  TrackerConfig config;
  std::array<ObjectModel, 4> models;
  std::array<std::vector<FaceFrame>, 4> face_frames;
  std::array<std::vector<SurfaceSample>, 4> samples;
  std::array<std::vector<EdgeBandSample>, 4> edge_bands;
  std::array<int, 4> band_count{0, 0, 0, 0};
  vpImage<unsigned char> grey;
  std::vector<vpColVector> cloud;
  std::array<int, 4> roi{0, 0, 0, 0};  // u0 v0 u1 v1 of the cloud's non-zero region

  // The moving-edge settings with their 180 convolution masks, built once with the tracker:
  // building them took 1.5 ms of the 2.4 ms a new ViSP tracker cost.
  static std::unique_ptr<const vpMe> makeMovingEdge(const TrackerConfig& config) {
    auto me = std::make_unique<vpMe>();
    me->setMaskSize(5);
    me->setMaskNumber(180);
    me->setRange(static_cast<unsigned int>(config.me_range_px));
    me->setThreshold(config.me_threshold);
    me->setMu1(0.5);
    me->setMu2(0.5);
    me->setSampleStep(config.me_sample_step_px);
    return me;
  }
  std::unique_ptr<const vpMe> moving_edge;

  // A new ViSP tracker for every request: one that was used before keeps part of that track's
  // state through the next initialisation (a pose 2 mm apart, or a refusal of good points after
  // a track that failed midway), so a verdict would depend on what was tracked before, and an
  // overlay drawn for the page would change the run. Building one costs about 0.9 ms.
  std::unique_ptr<vpMbGenericTracker> makeTracker(sim::PartClass part_class) const {
    int type = vpMbGenericTracker::EDGE_TRACKER;
    if (config.use_depth) type |= vpMbGenericTracker::DEPTH_DENSE_TRACKER;
    auto t = std::make_unique<vpMbGenericTracker>(1, type);
    t->setMovingEdge(*moving_edge);
    t->setAngleAppear(vpMath::rad(70.0));
    t->setAngleDisappear(vpMath::rad(80.0));
    t->setNearClippingDistance(0.05);
    t->setFarClippingDistance(5.0);
    t->setClipping(vpPolygon3D::NEAR_CLIPPING | vpPolygon3D::FAR_CLIPPING);
    t->setProjectionErrorComputation(true);
    t->setMaxIter(static_cast<unsigned int>(config.vvs_max_iterations));
    t->setGoodMovingEdgesRatioThreshold(config.visp_min_good_edge_ratio);
    if (config.use_depth) {
      const auto step = static_cast<unsigned int>(std::max(1, config.depth_sampling_step));
      t->setDepthDenseSamplingStep(step, step);
    }
    const auto& model = models[static_cast<std::size_t>(part_class)];
    // std::cout is the process's: two runs loading at once would each restore the other's
    // silenced buffer, leaving std::cout on a dead one. One load at a time.
    static std::mutex cout_redirect;
    const std::lock_guard<std::mutex> lock(cout_redirect);
    NullBuffer null_buffer;
    std::streambuf* saved = std::cout.rdbuf(&null_buffer);
    try {
      t->loadModel(model.cao_path);
    } catch (const vpException& e) {
      std::cout.rdbuf(saved);
      throw PerceptionError(model.cao_path + ": ViSP cannot load the model: " + e.getMessage());
    }
    std::cout.rdbuf(saved);
    return t;
  }

  // Largest distance between a click and its init point projected at X_CO (inf if behind).
  double clickResidual(const sim::CameraIntrinsics& K, const ObjectModel& model,
                       const Eigen::Isometry3d& X_CO, const std::vector<ImagePoint>& clicks) const {
    double worst = 0.0;
    for (std::size_t i = 0; i < clicks.size(); ++i) {
      const Eigen::Vector3d p_C = X_CO * model.init_points[i].p_O;
      if (p_C.z() <= 1e-3) return std::numeric_limits<double>::infinity();
      const ImagePoint q = project(K, p_C);
      worst = std::max(worst, std::hypot(q.u - clicks[i].u, q.v - clicks[i].v));
    }
    return worst;
  }

  bool selfOccluded(std::size_t cls, const Eigen::Vector3d& p_cam_O,
                    const Eigen::Vector3d& s_O) const {
    const Eigen::Vector3d d = s_O - p_cam_O;
    for (const auto& f : face_frames[cls]) {
      const double denom = f.normal.dot(d);
      if (std::abs(denom) < 1e-12) continue;
      const double t = f.normal.dot(f.origin - p_cam_O) / denom;
      if (t <= 1e-6 || t >= 1.0 - 1e-4) continue;
      const Eigen::Vector3d q = p_cam_O + t * d - f.origin;
      if (insidePolygon(f.polygon, {q.dot(f.e1), q.dot(f.e2)})) return true;
    }
    return false;
  }

  // Whether the frame's depth bears out a model surface point: -1 when the camera cannot tell
  // (facing away or at a grazing angle, outside the image, hidden by the model itself, no depth),
  // 1 when it agrees, 0 when not.
  // search_m > 0: any pixel within that distance (at the point's depth) may agree.
  int depthAgrees(const sim::RgbdFrame& frame, std::size_t cls, const Eigen::Isometry3d& X_CO,
                  const Eigen::Vector3d& p_cam_O, const Eigen::Vector3d& p_O,
                  const Eigen::Vector3d& n_O, double search_m = 0.0) const {
    const auto& K = frame.intrinsics;
    const Eigen::Vector3d p_C = X_CO * p_O;
    const Eigen::Vector3d n_C = X_CO.linear() * n_O;
    if (p_C.z() <= 0.05 || n_C.dot(p_C) >= -0.3 * p_C.norm()) return -1;
    const ImagePoint q = project(K, p_C);
    const int u = static_cast<int>(std::lround(q.u)), v = static_cast<int>(std::lround(q.v));
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) return -1;
    if (selfOccluded(cls, p_cam_O, p_O)) return -1;
    const double tol = config.gate.depth_tolerance_m + 3.0 * 0.001 * p_C.z() * p_C.z();
    const int r = static_cast<int>(std::ceil(search_m * K.fx / p_C.z()));
    bool any_depth = false;
    for (int dv = -r; dv <= r; ++dv) {
      for (int du = -r; du <= r; ++du) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= K.width || vv >= K.height) continue;
        const float z = frame.depth_m[static_cast<std::size_t>(vv) * K.width + uu];
        if (!(z > 0.0f)) continue;
        any_depth = true;
        if (std::abs(z - p_C.z()) < tol) return 1;
      }
    }
    return any_depth ? 0 : -1;
  }

  EdgeDepthAgreement edgeDepthAgreement(const sim::RgbdFrame& frame, sim::PartClass part_class,
                                        const Eigen::Isometry3d& X_CO) const {
    constexpr int kMinBandSamples = 8;  // fewer seen: that edge says nothing
    const std::size_t cls = static_cast<std::size_t>(part_class);
    const Eigen::Vector3d p_cam_O = X_CO.inverse().translation();
    std::vector<int> seen(static_cast<std::size_t>(band_count[cls]), 0);
    std::vector<int> agreeing(seen.size(), 0);
    for (const auto& s : edge_bands[cls]) {
      const int agrees =
          depthAgrees(frame, cls, X_CO, p_cam_O, s.p_O, s.n_O, s.ridge ? kRidgeSearchM : 0.0);
      if (agrees < 0) continue;
      ++seen[static_cast<std::size_t>(s.band)];
      agreeing[static_cast<std::size_t>(s.band)] += agrees;
    }
    EdgeDepthAgreement out;
    for (std::size_t b = 0; b < seen.size(); ++b) {
      if (seen[b] < kMinBandSamples) continue;
      ++out.edges;
      out.worst_share = std::min(out.worst_share,
                                 static_cast<double>(agreeing[b]) / static_cast<double>(seen[b]));
    }
    return out;
  }

  // Share of the model's visible surface samples whose depth agrees with the frame's depth.
  double depthInlierShare(const sim::RgbdFrame& frame, sim::PartClass part_class,
                          const Eigen::Isometry3d& X_CO) const {
    const auto& K = frame.intrinsics;
    const std::size_t cls = static_cast<std::size_t>(part_class);
    const Eigen::Vector3d p_cam_O = X_CO.inverse().translation();
    int inliers = 0, considered = 0;
    for (const auto& s : samples[cls]) {
      const Eigen::Vector3d p_C = X_CO * s.p_O;
      const Eigen::Vector3d n_C = X_CO.linear() * s.n_O;
      // Faces seen at a grazing angle are skipped: across one pixel their depth changes by more
      // than the tolerance.
      if (p_C.z() <= 0.05 || n_C.dot(p_C) >= -0.3 * p_C.norm()) continue;
      const ImagePoint q = project(K, p_C);
      const int u = static_cast<int>(std::lround(q.u)), v = static_cast<int>(std::lround(q.v));
      if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
      if (selfOccluded(cls, p_cam_O, s.p_O)) continue;
      const float z = frame.depth_m[static_cast<std::size_t>(v) * K.width + u];
      if (!(z > 0.0f)) continue;
      ++considered;
      const double tol = config.gate.depth_tolerance_m + 3.0 * 0.001 * p_C.z() * p_C.z();
      if (std::abs(z - p_C.z()) < tol) ++inliers;
    }
    return considered == 0 ? 0.0 : static_cast<double>(inliers) / considered;
  }
};

Tracker::Tracker(const std::string& models_dir, TrackerConfig config)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->moving_edge = Impl::makeMovingEdge(config);
  for (const auto cls : sim::kAllPartClasses) {
    const auto i = static_cast<std::size_t>(cls);
    impl_->models[i] = ObjectModel::load(models_dir, cls);
    for (const auto& face : impl_->models[i].faces)
      impl_->face_frames[i].push_back(faceFrame(face));
    impl_->samples[i] = sampleSurface(impl_->models[i]);
    for (const auto& face : impl_->models[i].faces) {
      const auto band = sampleEdgeBands(impl_->models[i], face, impl_->band_count[i]);
      impl_->edge_bands[i].insert(impl_->edge_bands[i].end(), band.begin(), band.end());
    }
    impl_->makeTracker(cls);  // a model ViSP cannot load fails here, not in the first request
  }
}

Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

const ObjectModel& Tracker::model(sim::PartClass part_class) const {
  return impl_->models[static_cast<std::size_t>(part_class)];
}

const TrackerConfig& Tracker::config() const { return impl_->config; }

EdgeDepthAgreement Tracker::edgeDepthAgreement(const sim::RgbdFrame& frame,
                                               sim::PartClass part_class,
                                               const Eigen::Isometry3d& X_CO) const {
  const auto& K = frame.intrinsics;
  if (frame.depth_m.size() != static_cast<std::size_t>(K.width) * K.height) return {};
  return impl_->edgeDepthAgreement(frame, part_class, X_CO);
}

std::string Tracker::validateClicks(const sim::RgbdFrame& frame, sim::PartClass part_class,
                                    const std::vector<ImagePoint>& clicks) const {
  const auto& model = this->model(part_class);
  const auto& K = frame.intrinsics;
  if (K.width <= 0 || K.height <= 0 ||
      frame.rgb.size() != static_cast<std::size_t>(K.width) * K.height * 3) {
    return "the frame has no RGB image of " + std::to_string(K.width) + "x" +
           std::to_string(K.height) + " pixels";
  }
  if (clicks.size() != model.init_points.size()) {
    return "expected " + std::to_string(model.init_points.size()) + " points for " +
           std::string(sim::toString(part_class)) + ", got " + std::to_string(clicks.size());
  }
  for (std::size_t i = 0; i < clicks.size(); ++i) {
    const auto& p = clicks[i];
    const std::string which = "point " + std::to_string(i + 1);
    if (!std::isfinite(p.u) || !std::isfinite(p.v)) return which + " is not a finite number";
    if (p.u < 0.0 || p.v < 0.0 || p.u > K.width - 1 || p.v > K.height - 1) {
      std::ostringstream out;
      out << which << " (" << p.u << ", " << p.v << ") is outside the " << K.width << "x"
          << K.height << " image";
      return out.str();
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (std::hypot(p.u - clicks[j].u, p.v - clicks[j].v) < kMinClickSeparationPx) {
        return which + " duplicates point " + std::to_string(j + 1);
      }
    }
  }
  return {};
}

TrackResult Tracker::track(const sim::RgbdFrame& frame, sim::PartClass part_class,
                           const std::vector<ImagePoint>& clicks) {
  // ViSP's depth features use OpenMP; on the run's own thread one OpenMP thread is faster on our
  // shared 2-core machines (no spinning team) and keeps the run deterministic.
  omp_set_num_threads(1);
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  TrackResult result;
  const auto finish = [&](Verdict verdict, std::string reason) {
    result.verdict = verdict;
    result.reason = std::move(reason);
    result.elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    result.cpu_ms = 1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    if (verdict != Verdict::kAccepted) {
      logger()->debug("{} {}: {}", sim::toString(part_class), toString(verdict), result.reason);
    }
    return result;
  };
  if (std::string invalid = validateClicks(frame, part_class, clicks); !invalid.empty()) {
    return finish(Verdict::kInvalidInput, std::move(invalid));
  }
  const auto& K = frame.intrinsics;
  const auto& gate = impl_->config.gate;
  const auto& model = this->model(part_class);
  const bool have_depth = frame.depth_m.size() == static_cast<std::size_t>(K.width) * K.height;
  try {
    const auto tracker = impl_->makeTracker(part_class);
    auto& t = *tracker;
    const vpCameraParameters cam(K.fx, K.fy, K.cx, K.cy);
    t.setCameraParameters(cam);
    auto& I = impl_->grey;
    I.resize(static_cast<unsigned int>(K.height), static_cast<unsigned int>(K.width));
    vpImageConvert::RGBToGrey(const_cast<unsigned char*>(frame.rgb.data()), I.bitmap,
                              static_cast<unsigned int>(K.width * K.height));

    std::vector<vpImagePoint> points_2d;
    std::vector<vpPoint> points_3d;
    for (std::size_t i = 0; i < clicks.size(); ++i) {
      points_2d.emplace_back(clicks[i].v, clicks[i].u);  // vpImagePoint is (row, column)
      const auto& p = model.init_points[i].p_O;
      points_3d.emplace_back(p.x(), p.y(), p.z());
    }
    t.initFromPoints(I, points_2d, points_3d);
    result.X_CO_init = fromVisp(t.getPose());
    result.X_CO = result.X_CO_init;
    result.init_residual_px = impl_->clickResidual(K, model, result.X_CO_init, clicks);
    if (!(result.init_residual_px <= gate.max_init_residual_px)) {
      std::ostringstream out;
      out.precision(3);
      out << "the clicks do not fit the " << sim::toString(part_class) << " model (worst residual "
          << result.init_residual_px << " px > " << gate.max_init_residual_px
          << " px): wrong order, wrong part or far from the corners";
      return finish(Verdict::kRejected, out.str());
    }

    const bool use_depth = impl_->config.use_depth && have_depth;
    std::map<std::string, const vpImage<unsigned char>*> images;
    std::map<std::string, const std::vector<vpColVector>*> clouds;
    std::map<std::string, unsigned int> widths, heights;
    if (use_depth) {
      // Only the region around the part at the initial pose is converted (the rest stays zero,
      // which ViSP skips): a full 640x480 cloud costs more than the tracking itself.
      auto& cloud = impl_->cloud;
      const std::size_t n = static_cast<std::size_t>(K.width) * K.height;
      if (cloud.size() != n) {
        cloud.assign(n, vpColVector(3, 0.0));
        impl_->roi = {0, 0, 0, 0};
      }
      for (int v = impl_->roi[1]; v < impl_->roi[3]; ++v) {
        for (int u = impl_->roi[0]; u < impl_->roi[2]; ++u) {
          cloud[static_cast<std::size_t>(v) * K.width + u] = 0.0;
        }
      }
      double u_lo = K.width, v_lo = K.height, u_hi = 0.0, v_hi = 0.0;
      for (const auto& p_O : model.vertices_O) {
        const Eigen::Vector3d p_C = result.X_CO_init * p_O;
        if (p_C.z() <= 0.01) continue;
        const ImagePoint q = project(K, p_C);
        u_lo = std::min(u_lo, q.u);
        v_lo = std::min(v_lo, q.v);
        u_hi = std::max(u_hi, q.u);
        v_hi = std::max(v_hi, q.v);
      }
      constexpr double kMarginPx = 16.0;
      const auto clampTo = [](double x, int hi) {
        return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi)));
      };
      impl_->roi = {clampTo(u_lo - kMarginPx, K.width), clampTo(v_lo - kMarginPx, K.height),
                    clampTo(u_hi + kMarginPx, K.width), clampTo(v_hi + kMarginPx, K.height)};
      for (int v = impl_->roi[1]; v < impl_->roi[3]; ++v) {
        for (int u = impl_->roi[0]; u < impl_->roi[2]; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * K.width + u;
          const double z = frame.depth_m[i];
          if (!(z > 0.0)) continue;
          auto& c = cloud[i];
          c[0] = (u - K.cx) / K.fx * z;
          c[1] = (v - K.cy) / K.fy * z;
          c[2] = z;
        }
      }
      // About kDepthSamples dense-depth points whatever the part's size in the image: small
      // parts (the bracket) need every pixel they have, large plates would only cost time.
      constexpr double kDepthSamples = 2500.0;
      const double roi_area = static_cast<double>(impl_->roi[2] - impl_->roi[0]) *
                              static_cast<double>(impl_->roi[3] - impl_->roi[1]);
      const auto step = static_cast<unsigned int>(
          std::clamp(std::lround(std::sqrt(roi_area / kDepthSamples)), 1L,
                     static_cast<long>(std::max(1, impl_->config.depth_sampling_step))));
      t.setDepthDenseSamplingStep(step, step);
      const std::string name = t.getCameraNames().front();
      images[name] = &I;
      clouds[name] = &cloud;
      widths[name] = static_cast<unsigned int>(K.width);
      heights[name] = static_cast<unsigned int>(K.height);
    }
    for (int k = 0; k < impl_->config.track_iterations; ++k) {
      if (use_depth) {
        t.track(images, clouds, widths, heights);
      } else {
        t.track(I);
      }
    }
    result.X_CO = fromVisp(t.getPose());
    result.projection_error_deg = t.getProjectionError();
    // Surviving moving-edge sites with a robust weight above 0.5 are the valid ones; the share is
    // taken against the sites the visible model edges would carry, since ViSP drops the sites it
    // finds no edge for.
    const vpColVector weights = t.getRobustWeights();
    const unsigned int n_edge = std::min(t.getNbFeaturesEdge(), weights.size());
    for (unsigned int i = 0; i < n_edge; ++i) result.valid_edges += weights[i] > 0.5 ? 1 : 0;
    double expected_sites = 0.0;
    std::list<vpMbtDistanceLine*> lines;
    t.getLline(lines);
    for (const vpMbtDistanceLine* line : lines) {
      if (line == nullptr || !line->isVisible() || !line->isTracked()) continue;
      const Eigen::Vector3d a_C =
          result.X_CO * Eigen::Vector3d(line->p1->get_oX(), line->p1->get_oY(), line->p1->get_oZ());
      const Eigen::Vector3d b_C =
          result.X_CO * Eigen::Vector3d(line->p2->get_oX(), line->p2->get_oY(), line->p2->get_oZ());
      if (a_C.z() <= 0.0 || b_C.z() <= 0.0) continue;
      const ImagePoint a = project(K, a_C), b = project(K, b_C);
      expected_sites += std::hypot(a.u - b.u, a.v - b.v) / impl_->config.me_sample_step_px;
    }
    result.total_edges = std::max(result.valid_edges, static_cast<int>(expected_sites));
  } catch (const vpException& e) {
    return finish(Verdict::kRejected, std::string("tracking failed: ") + e.getMessage());
  } catch (const std::exception& e) {
    return finish(Verdict::kRejected, std::string("tracking failed: ") + e.what());
  }
  result.valid_edge_share =
      result.total_edges == 0 ? 0.0 : static_cast<double>(result.valid_edges) / result.total_edges;
  result.click_residual_px = impl_->clickResidual(K, model, result.X_CO, clicks);
  const Eigen::Vector3d top_centre_O(0.5 * (model.bbox_min_O.x() + model.bbox_max_O.x()),
                                     0.5 * (model.bbox_min_O.y() + model.bbox_max_O.y()),
                                     model.bbox_max_O.z());
  const Eigen::Vector3d p_C = result.X_CO * top_centre_O;
  result.grasp_face_cos =
      p_C.norm() > 0 ? (result.X_CO.linear() * Eigen::Vector3d::UnitZ()).dot(-p_C.normalized())
                     : 0.0;
  if (have_depth)
    result.depth_inlier_share = impl_->depthInlierShare(frame, part_class, result.X_CO);

  std::ostringstream why;
  why.precision(3);
  if (!(result.projection_error_deg <= gate.max_projection_error_deg)) {
    why << "projection error " << result.projection_error_deg << " deg > "
        << gate.max_projection_error_deg << " deg";
  } else if (result.valid_edges < gate.min_valid_edges ||
             result.valid_edge_share < gate.min_valid_edge_share) {
    why << "too few valid moving edges (" << result.valid_edges << " of " << result.total_edges
        << ", need " << gate.min_valid_edges << " and a share of " << gate.min_valid_edge_share
        << ")";
  } else if (!(result.click_residual_px <= gate.max_click_residual_px)) {
    why << "the tracked model is " << result.click_residual_px << " px from a click (> "
        << gate.max_click_residual_px << " px): the clicks are far from the corners it found";
  } else if (result.grasp_face_cos < gate.min_grasp_face_cos) {
    why << "the grasp face is turned away from the camera (cos " << result.grasp_face_cos << ")";
  } else if (have_depth && result.depth_inlier_share < gate.min_depth_inlier_share) {
    why << "the model does not match the depth image (" << result.depth_inlier_share
        << " of its visible surface agrees, need " << gate.min_depth_inlier_share << ")";
  }
  if (!why.str().empty()) return finish(Verdict::kRejected, why.str());
  return finish(Verdict::kAccepted, {});
}

std::vector<std::uint8_t> Tracker::overlayRgb(const sim::RgbdFrame& frame,
                                              sim::PartClass part_class,
                                              const Eigen::Isometry3d& X_CO,
                                              const std::vector<ImagePoint>& clicks) {
  const auto& K = frame.intrinsics;
  const std::size_t n = static_cast<std::size_t>(K.width) * K.height * 3;
  if (K.width <= 0 || K.height <= 0 || frame.rgb.size() != n) {
    throw PerceptionError("overlay: the frame has no RGB image of its intrinsics' size");
  }
  std::vector<std::uint8_t> out(frame.rgb);
  cv::Mat image(K.height, K.width, CV_8UC3, out.data());
  const auto tracker = impl_->makeTracker(part_class);
  auto& t = *tracker;
  const vpCameraParameters cam(K.fx, K.fy, K.cx, K.cy);
  t.setCameraParameters(cam);
  // getModelForDisplay() draws only what an initialised tracker sees: initialise at X_CO.
  auto& I = impl_->grey;
  I.resize(static_cast<unsigned int>(K.height), static_cast<unsigned int>(K.width));
  vpImageConvert::RGBToGrey(const_cast<unsigned char*>(frame.rgb.data()), I.bitmap,
                            static_cast<unsigned int>(K.width * K.height));
  try {
    t.initFromPose(I, toVisp(X_CO));
  } catch (const vpException& e) {
    throw PerceptionError(std::string("overlay: ViSP cannot place the model: ") + e.getMessage());
  }
  const auto lines = t.getModelForDisplay(static_cast<unsigned int>(K.width),
                                          static_cast<unsigned int>(K.height), toVisp(X_CO), cam);
  const cv::Scalar green(40, 255, 40);  // the buffer is RGB
  for (const auto& l : lines) {
    if (l.size() < 5 || l[0] != 0.0) continue;  // 0 = line: i1 j1 i2 j2 (row, column)
    cv::line(image, cv::Point2d(l[2], l[1]), cv::Point2d(l[4], l[3]), green, 2, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < clicks.size(); ++i) {
    if (!std::isfinite(clicks[i].u) || !std::isfinite(clicks[i].v)) continue;
    const cv::Point2d p(clicks[i].u, clicks[i].v);
    cv::circle(image, p, 5, cv::Scalar(255, 200, 0), 2, cv::LINE_AA);
    cv::putText(image, std::to_string(i + 1), p + cv::Point2d(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 200, 0), 1, cv::LINE_AA);
  }
  return out;
}

std::vector<std::uint8_t> Tracker::overlayPng(const sim::RgbdFrame& frame,
                                              sim::PartClass part_class,
                                              const Eigen::Isometry3d& X_CO,
                                              const std::vector<ImagePoint>& clicks) {
  std::vector<std::uint8_t> rgb = overlayRgb(frame, part_class, X_CO, clicks);
  cv::Mat image(frame.intrinsics.height, frame.intrinsics.width, CV_8UC3, rgb.data());
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> png;
  cv::imencode(".png", bgr, png);
  return png;
}

}  // namespace evb::perception
