// The robot-and-world collision model of the arm planners (FCL behind a pimpl): robot links from
// the URDF, an optional held part on the cup, and the static scene and parts as obstacles; fast
// conservative tests (planning/collision_primitives.h) in front of FCL.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "planning/arm_types.h"
#include "planning/kinematics.h"
#include "sim/types.h"

namespace evb::planning {

/// Fixed at construction: the safety margin the planners keep to the world.
struct CollisionOptions {
  double margin_m = 0.01;
  /// isValid decides with spheres over the cylinders and exact box tests first and asks FCL only
  /// for the pairs those cannot decide; off: FCL for every pair (the reference, for tests).
  bool fast_checks = true;
};

/// How isValid's pair tests were decided since the model was made (diagnostics, benchmarks).
struct CollisionStats {
  std::uint64_t queries = 0;      // isValid calls that reached the collision tests
  std::uint64_t pair_tests = 0;   // shape pairs tested after the bounding-volume cull
  std::uint64_t exact_pairs = 0;  // pairs the fast tests left to FCL
};

/// What one query checks. With use_margin the robot and the held part keep margin_m to the world;
/// without it only real contact counts (the last few cm of an approach to a part on the tray).
struct CheckOptions {
  bool use_margin = true;
  bool check_self = true;
  bool check_held_part = true;        // the held part against the world and the arm
  std::vector<int> ignored_body_ids;  // scene bodies to ignore entirely
  // Bodies only the cup may touch (the part being grasped): ignored for the shapes of the link
  // that carries the tool frame, still checked for every other link (camera, housing, wrist).
  std::vector<int> cup_contact_body_ids;
};

/// The first colliding pair a query found, by body/link names.
struct Contact {
  std::string a;
  std::string b;
};

/// Collision and clearance queries for an arm configuration at a fixed base pose. The robot's
/// links come from the URDF collision geometry; links separated by at most one joint never count
/// as colliding (allowed list). The base body is checked against the arm and the held part, not
/// against the world (placing the base is navigation's job). Not thread-safe: one per thread.
class CollisionModel {
 public:
  explicit CollisionModel(const Kinematics& kinematics, CollisionOptions options = {});
  ~CollisionModel();
  CollisionModel(CollisionModel&&) noexcept;
  CollisionModel& operator=(CollisionModel&&) noexcept;

  /// Replaces the obstacles by every non-robot body of the scene at its current pose.
  void setScene(const sim::SceneGeometry& scene);
  /// Pose of the robot base in W.
  void setBasePose(const sim::Pose2& base);
  sim::Pose2 basePose() const;
  Eigen::Isometry3d X_WB() const;
  /// Attaches a held part (shapes in its frame O) at X_EO on the cup; its scene body, if any, is
  /// ignored as an obstacle while held.
  void attachPart(const std::vector<sim::Shape>& shapes_O, const Eigen::Isometry3d& X_EO,
                  int scene_body_id = -1);
  void detachPart();
  bool holdsPart() const;

  /// True if q is within the joint limits and collision-free under `check`.
  bool isValid(const ArmConfig& q, const CheckOptions& check = {}) const;
  /// The first colliding pair, or nullopt when q is valid.
  std::optional<Contact> findContact(const ArmConfig& q, const CheckOptions& check = {}) const;
  /// Smallest distance (m) from the arm and held part (true geometry) to the world; <= 0 when
  /// touching or penetrating. Slower than isValid: for tests and diagnostics.
  double worldClearance(const ArmConfig& q, const CheckOptions& check = {}) const;

  const Kinematics& kinematics() const;
  const CollisionOptions& options() const;
  /// Radius around the cup of the held part (0 when none), for motion-resolution bounds.
  double heldPartRadius() const;
  /// Number of self-collision pairs checked (all robot pairs minus the allowed list).
  int selfCollisionPairCount() const;
  const CollisionStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::planning
