// The search for parts: the tray map decides where to look and whether to ask at all.
#include "server/mission/part_search.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "perception/object_model.h"
#include "perception/self_initializer.h"
#include "perception/tracker.h"
#include "planning/arm_types.h"
#include "planning/kinematics.h"
#include "server/mission/mission_log.h"

namespace evb::mission {
namespace {

perception::TrayFloor trayFloor(const sim::TraySpec& tray) {
  return {tray.center_m, 2.0 * tray.innerHalfSize(), tray.floor_top_z_m};
}

}  // namespace

PartSearch::PartSearch(const sim::Scenario& scenario, const planning::Kinematics& kinematics,
                       const perception::Tracker& tracker, const sim::CameraIntrinsics& intrinsics)
    : scenario_(scenario),
      kinematics_(kinematics),
      tracker_(tracker),
      intrinsics_(intrinsics),
      tray_map_(trayFloor(scenario.tray)) {
  for (const sim::PartClass part_class : sim::kAllPartClasses) {
    all_models_.push_back(&tracker.model(part_class));
  }
}

void PartSearch::integrate(const sim::RgbdFrame& frame, const Eigen::Isometry3d& X_WC) {
  tray_map_.integrate(frame.depth_m, frame.intrinsics, X_WC);
}

// A part out of reach may have been so because of this one (the gripper touched it on the way
// down): within this distance of their centres, parts are neighbours.
constexpr double kNeighbourDistance_m = 0.6;

// Guesses of one part from two views, or of one blob (a half turn, a corner), lie this close.
constexpr double kSamePart_m = 0.05;

void PartSearch::clearPart(const Eigen::Isometry3d& X_WO, sim::PartClass part_class) {
  tray_map_.clearPart(X_WO, tracker_.model(part_class), 0.02);
  const Eigen::Vector2d gone = X_WO.translation().head<2>();
  std::erase_if(cut_, [&](const CutPart& cut) {
    return (cut.X_WO.translation().head<2>() - gone).norm() <= kSamePart_m;
  });
  std::erase_if(set_aside_, [&](const SetAside& entry) {
    return entry.until == Until::kNeighbourLeaves &&
           (entry.position - gone).norm() <= kNeighbourDistance_m;
  });
}

void PartSearch::setAside(const Eigen::Isometry3d& X_WO, sim::PartClass part_class, Until until) {
  set_aside_.push_back({X_WO.translation().head<2>(), part_class, until});
}

std::vector<Eigen::Vector2d> PartSearch::setAside(sim::PartClass part_class) const {
  std::vector<Eigen::Vector2d> positions;
  for (const SetAside& entry : set_aside_) {
    if (entry.part_class == part_class) positions.push_back(entry.position);
  }
  return positions;
}

bool PartSearch::mayBeInView(sim::PartClass part_class, const Eigen::Isometry3d& X_WC) const {
  const std::vector<perception::TrayBlob> blobs = tray_map_.blobs();
  if (missionLog()->should_log(spdlog::level::debug)) {
    for (const perception::TrayBlob& b : blobs) {
      if (!perception::blobInView(b, scenario_.tray.floor_top_z_m, X_WC, intrinsics_, -10.0)) {
        continue;
      }
      missionLog()->debug(
          "in view: blob at ({:.3f}, {:.3f}) {:.3f} x {:.3f} (at most {:.3f} x {:.3f}), top "
          "{:.4f} m; may hold {}: {}",
          b.center_W.x(), b.center_W.y(), b.length_m, b.width_m, b.max_length_m, b.max_width_m,
          b.top_height_m, sim::toString(part_class),
          perception::blobMayHold(b, tracker_.model(part_class), all_models_));
    }
  }
  return mayBeInView(part_class, X_WC, blobs);
}

// The operator must see every init point 4 px inside the image, but a missed part costs a whole
// new search and a wrong question only the operator's answer, so a blob whose extent is known may
// reach a little past that. A blob of unknown extent must keep clear of the edge: there the image
// cut it.
bool PartSearch::mayBeInView(sim::PartClass part_class, const Eigen::Isometry3d& X_WC,
                             const std::vector<perception::TrayBlob>& blobs) const {
  constexpr double kKnownExtentMarginPx = -6.0, kUnknownExtentMarginPx = 6.0;
  const perception::ObjectModel& model = tracker_.model(part_class);
  const auto init_heights = perception::initPointHeights(model);
  const std::vector<Eigen::Vector2d> aside = setAside(part_class);
  for (const perception::TrayBlob& blob : blobs) {
    // A blob that is a part set aside shows nothing new (within the self-initialiser's radius).
    if (perception::isSetAside(aside, blob.center_W,
                               perception::SelfInitConfig{}.set_aside_radius_m)) {
      continue;
    }
    const double margin_px =
        std::isinf(blob.max_length_m) ? kUnknownExtentMarginPx : kKnownExtentMarginPx;
    if (perception::blobMayHold(blob, model, all_models_) &&
        perception::blobInView(blob, scenario_.tray.floor_top_z_m, X_WC, intrinsics_, margin_px,
                               init_heights.first, init_heights.second)) {
      return true;
    }
  }
  return false;
}

Eigen::Isometry3d PartSearch::viewPointCamera(const sim::Pose2& view_pose) const {
  return planning::toIsometry(view_pose) *
         kinematics_.cameraPose(sim::toArmConfig(scenario_.look_at_table_rad));
}

std::vector<skills::NamedPose> PartSearch::viewPoints(std::optional<sim::PartClass> for_class) {
  // A part the last view of its class cut comes first, seen whole from a view point slid along
  // its side: a cheaper try than the next view point, which may cut it as well.
  while (for_class) {
    const auto cut = std::find_if(cut_.begin(), cut_.end(),
                                  [&](const CutPart& c) { return c.part_class == *for_class; });
    if (cut == cut_.end()) break;
    const Eigen::Isometry3d X_WO = cut->X_WO;
    cut_.erase(cut);
    const std::optional<skills::NamedPose> view = centredView(*for_class, X_WO);
    if (!view) continue;
    centred_on_.push_back(X_WO.translation().head<2>());
    centred_view_ = view->pose;
    return {*view};
  }
  std::vector<skills::NamedPose> open;
  for (const auto& [id, view] : scenario_.view_points) {
    if (for_class && exhausted_.count({id, *for_class})) continue;
    open.push_back({id, view.pose});
  }
  if (!for_class) return open;
  // Every view point was searched in vain: start over (parts may have fallen back in view), and
  // ask the operator everywhere, whatever the depth images showed.
  if (open.empty()) {
    for (const auto& [id, view] : scenario_.view_points) {
      exhausted_.erase({id, *for_class});
      open.push_back({id, view.pose});
    }
    distrusted_.insert(*for_class);
    return open;
  }
  if (distrusted_.count(*for_class)) return open;
  // First where the tray map shows something that may be a part of the class, whole in view;
  // then where it has never seen the floor; then the rest.
  std::vector<skills::NamedPose> showing, unseen;
  const std::vector<perception::TrayBlob> blobs = tray_map_.blobs();
  for (const skills::NamedPose& view : open) {
    const Eigen::Isometry3d X_WC = viewPointCamera(view.pose);
    if (mayBeInView(*for_class, X_WC, blobs)) {
      showing.push_back(view);
    } else if (tray_map_.unobservedAreaInView(X_WC, intrinsics_, 20.0) >= 0.01) {
      unseen.push_back(view);
    }
  }
  if (showing.empty()) {
    // Only parts set aside as out of reach are left to show: their neighbours did not leave, but
    // they are the class's last chance, so they count again.
    const auto before = set_aside_.size();
    std::erase_if(set_aside_, [&](const SetAside& entry) {
      return entry.part_class == *for_class && entry.until == Until::kNeighbourLeaves;
    });
    if (set_aside_.size() != before) {
      for (const skills::NamedPose& view : open) {
        if (mayBeInView(*for_class, viewPointCamera(view.pose), blobs)) showing.push_back(view);
      }
    }
  }
  if (!showing.empty()) return showing;
  if (!unseen.empty()) return unseen;
  return open;
}

std::string PartSearch::nearestViewPoint(const sim::Pose2& here) const {
  std::string best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const auto& [id, view] : scenario_.view_points) {
    const double d = std::hypot(view.pose.x - here.x, view.pose.y - here.y);
    if (d < best_distance) {
      best_distance = d;
      best = id;
    }
  }
  return best;
}

void PartSearch::exhaust(const std::string& view_point, sim::PartClass part_class) {
  exhausted_.insert({view_point, part_class});
}

std::string PartSearch::searchedInVain(const sim::Pose2& here, sim::PartClass part_class) {
  const std::string view_point = nearestViewPoint(here);
  constexpr double kAtView_m = 0.15;  // the navigation's tolerance, and then some
  if (centred_view_ &&
      std::hypot(centred_view_->x - here.x, centred_view_->y - here.y) <= kAtView_m) {
    centred_view_.reset();
    return view_point;
  }
  exhaust(view_point, part_class);
  return view_point;
}

void PartSearch::cutByEdge(sim::PartClass part_class, const std::vector<Eigen::Isometry3d>& X_WO) {
  for (const Eigen::Isometry3d& pose : X_WO) {
    const Eigen::Vector2d at = pose.translation().head<2>();
    const auto near = [&](const Eigen::Vector2d& p) { return (p - at).norm() <= kSamePart_m; };
    if (std::any_of(centred_on_.begin(), centred_on_.end(), near)) continue;
    if (std::any_of(cut_.begin(), cut_.end(), [&](const CutPart& c) {
          return c.part_class == part_class && near(c.X_WO.translation().head<2>());
        })) {
      continue;
    }
    cut_.push_back({part_class, pose});
  }
}

std::optional<skills::NamedPose> PartSearch::centredView(sim::PartClass part_class,
                                                         const Eigen::Isometry3d& X_WO) const {
  // Sliding the base along its heading moves the camera, and where it looks, by as much; it
  // stays on the line the view point was chosen on (beside the table, clear of it).
  constexpr double kMaxSlide_m = 0.6, kMarginPx = 20.0;
  const perception::ObjectModel& model = tracker_.model(part_class);
  const Eigen::Vector3d lo = model.bbox_min_O, hi = model.bbox_max_O;
  const Eigen::Vector3d centre_W = X_WO * (0.5 * (lo + hi));
  std::optional<skills::NamedPose> best;
  double best_slide = kMaxSlide_m;
  for (const auto& [id, view] : scenario_.view_points) {
    const Eigen::Isometry3d X_WC = viewPointCamera(view.pose);
    const Eigen::Vector3d eye = X_WC.translation(), axis = X_WC.linear().col(2);
    if (axis.z() > -1e-3) continue;  // not looking down at the tray
    const Eigen::Vector3d aim = eye + (centre_W.z() - eye.z()) / axis.z() * axis;
    const Eigen::Vector2d heading(std::cos(view.pose.yaw), std::sin(view.pose.yaw));
    const double slide = (centre_W - aim).head<2>().dot(heading);
    if (std::abs(slide) >= best_slide) continue;
    const sim::Pose2 pose{view.pose.x + slide * heading.x(), view.pose.y + slide * heading.y(),
                          view.pose.yaw};
    const Eigen::Isometry3d X_CO = viewPointCamera(pose).inverse() * X_WO;
    bool whole = true;
    for (int corner = 0; corner < 8 && whole; ++corner) {
      const Eigen::Vector3d p_O((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                                (corner & 4) ? hi.z() : lo.z());
      const Eigen::Vector3d p_C = X_CO * p_O;
      const sim::ImagePoint q = perception::project(intrinsics_, p_C);
      whole = p_C.z() > 0.05 && q.u >= kMarginPx && q.v >= kMarginPx &&
              q.u <= intrinsics_.width - kMarginPx && q.v <= intrinsics_.height - kMarginPx;
    }
    if (!whole) continue;
    best_slide = std::abs(slide);
    best = skills::NamedPose{id + "_slid", pose};
  }
  return best;
}

}  // namespace evb::mission
