// Where to look for a part of a class: a height map of the tray from the robot's own depth
// images, which view points it shows a candidate from, and which view points were searched in
// vain for a class.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "bt/skills/robot.h"
#include "perception/tray_map.h"
#include "sim/scenario.h"

namespace evb::perception {
class Tracker;
}
namespace evb::planning {
class Kinematics;
}

namespace evb::mission {

/// The search state of one trial. Every input is the robot's own: depth frames, its pose
/// estimate, the CAD models' sizes.
class PartSearch {
 public:
  PartSearch(const sim::Scenario& scenario, const planning::Kinematics& kinematics,
             const perception::Tracker& tracker, const sim::CameraIntrinsics& intrinsics);

  /// A depth frame seen from the estimated camera pose X_WC goes into the tray map.
  void integrate(const sim::RgbdFrame& frame, const Eigen::Isometry3d& X_WC);
  /// The part grasped at X_WO has left the tray.
  void clearPart(const Eigen::Isometry3d& X_WO, sim::PartClass part_class);
  /// How long a part stays set aside: to the end of the trial (given up), or until a part
  /// near it leaves the tray (out of reach, perhaps because of that neighbour).
  enum class Until { kEnd, kNeighbourLeaves };
  /// The part of the class at X_WO stays in the map (something to keep clear of), but searches
  /// of its class do not look for it again, for as long as `until` says.
  void setAside(const Eigen::Isometry3d& X_WO, sim::PartClass part_class, Until until);
  /// The floor positions of the class's parts set aside now.
  std::vector<Eigen::Vector2d> setAside(sim::PartClass part_class) const;

  /// Whether the tray map shows, whole in the view of a camera at X_WC, something that may be a
  /// part of the class.
  bool mayBeInView(sim::PartClass part_class, const Eigen::Isometry3d& X_WC) const;
  /// Whether the class's search still trusts the tray map (not after every view point failed).
  bool trustsTrayMap(sim::PartClass part_class) const { return !distrusted_.count(part_class); }

  /// The view points from which parts of `for_class` may still be seen, the most promising
  /// first (all when nullopt). When every view point was searched in vain, starts over and stops
  /// trusting the tray map for the class.
  std::vector<skills::NamedPose> viewPoints(std::optional<sim::PartClass> for_class);
  /// The view point a search at `here` belongs to.
  std::string nearestViewPoint(const sim::Pose2& here) const;
  /// No part of the class is to be found from this view point (until all are exhausted).
  void exhaust(const std::string& view_point, sim::PartClass part_class);
  /// A search at `here` found no part of the class it could resolve: the view point it belongs
  /// to is exhausted for the class, unless `here` is a view centred on a part the image's edge
  /// cut (not a view point of its own). Returns the view point's name, for messages.
  std::string searchedInVain(const sim::Pose2& here, sim::PartClass part_class);
  /// Poses of the class's parts as the self-initialiser guessed them, which the image's edge
  /// cut: the class's next search begins at a view point slid along its side so that one of them
  /// lies whole in the image, where such a slide exists. Each position is offered once.
  void cutByEdge(sim::PartClass part_class, const std::vector<Eigen::Isometry3d>& X_WO);

  const perception::TrayMap& trayMap() const { return tray_map_; }

 private:
  bool mayBeInView(sim::PartClass part_class, const Eigen::Isometry3d& X_WC,
                   const std::vector<perception::TrayBlob>& blobs) const;
  Eigen::Isometry3d viewPointCamera(const sim::Pose2& view_pose) const;
  // The view point slid along its side the least so that the part at X_WO lies whole in the
  // image, within a limited slide.
  std::optional<skills::NamedPose> centredView(sim::PartClass part_class,
                                               const Eigen::Isometry3d& X_WO) const;

  const sim::Scenario& scenario_;
  const planning::Kinematics& kinematics_;
  const perception::Tracker& tracker_;
  sim::CameraIntrinsics intrinsics_;
  perception::TrayMap tray_map_;
  std::vector<const perception::ObjectModel*> all_models_;
  std::set<std::pair<std::string, sim::PartClass>> exhausted_;
  std::set<sim::PartClass> distrusted_;
  struct CutPart {
    sim::PartClass part_class;
    Eigen::Isometry3d X_WO;
  };
  std::vector<CutPart> cut_;                 // waiting for a centred view
  std::vector<Eigen::Vector2d> centred_on_;  // floor positions a centred view was offered for
  std::optional<sim::Pose2> centred_view_;   // the last centred view offered
  struct SetAside {
    Eigen::Vector2d position;
    sim::PartClass part_class;
    Until until;
  };
  std::vector<SetAside> set_aside_;
};

}  // namespace evb::mission
