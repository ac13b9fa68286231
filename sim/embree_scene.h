// Private to sim (include only from sim/*.cpp): the Embree 3 mirror of a SceneGeometry that the
// camera, the lasers and the occupancy map builder trace rays through.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "sim/types.h"

namespace evb::sim {

/// A linear-light colour, precomputed from a Shape's sRGB colour for shading.
struct LinearRgb {
  float r = 0.f, g = 0.f, b = 0.f;
};

/// Embree scenes mirrored from a SceneGeometry. Static bodies go into one scene built once (in W);
/// every other body gets its own child scene (in its body frame B) built once and an instance whose
/// transform follows X_WB; sync() recommits only the instances whose pose_version changed and
/// rebuilds the instance set when structure_version changes. Three top-level views:
/// all bodies (camera), all but the robot (lasers), static only (occupancy map).
class EmbreeScene {
 public:
  /// What a ray hit, resolved from Embree's (instID, geomID).
  struct HitTarget {
    int body_id = -1;
    LinearRgb color;
  };

  /// context_filter: let RTCIntersectContext::filter see every hit of staticScene() (used to
  /// collect all crossings along a ray; off for the sensors, where it would cost speed).
  explicit EmbreeScene(bool context_filter = false);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  /// Brings the mirror up to date with `scene`. Cheap when nothing moved.
  void sync(const SceneGeometry& scene);

  RTCScene allScene() const { return top_all_; }
  RTCScene noRobotScene() const { return top_no_robot_; }
  RTCScene staticScene() const { return static_scene_; }

  /// Resolves a hit of allScene()/noRobotScene() (inst_id = the instance) or of staticScene()
  /// (inst_id = RTC_INVALID_GEOMETRY_ID). Returns nullptr for an unknown id.
  const HitTarget* target(unsigned inst_id, unsigned geom_id) const {
    const Slot* slot;
    if (inst_id == RTC_INVALID_GEOMETRY_ID) {
      slot = &slots_[0];
    } else {
      if (inst_id >= slots_.size()) return nullptr;
      slot = &slots_[inst_id];
    }
    if (geom_id >= slot->targets.size()) return nullptr;
    return &slot->targets[geom_id];
  }
  /// World-frame rotation of the instance (row-major 3x3) to turn object-space normals into W.
  const std::array<float, 9>& rotation(unsigned inst_id) const {
    return inst_id == RTC_INVALID_GEOMETRY_ID ? slots_[0].R_WB : slots_[inst_id].R_WB;
  }

  /// Counters for tests and benchmarks.
  std::uint64_t staticBuilds() const { return static_builds_; }
  std::uint64_t instanceCommits() const { return instance_commits_; }
  std::uint64_t childBuilds() const { return child_builds_; }
  std::size_t triangleCount() const { return triangle_count_; }

  /// Number of segments around a cylinder's axis in its tessellation.
  static constexpr int kCylinderSegments = 32;

 private:
  // slots_[0] is the static scene; slots_[k>0] an instanced moving body (k = its instance id).
  struct Slot {
    bool used = false;
    int body_id = -1;
    BodyKind kind = BodyKind::kStatic;
    std::uint64_t pose_version = 0;
    RTCScene child = nullptr;
    RTCGeometry instance = nullptr;
    std::vector<HitTarget> targets;  // by geomID in the child (static: by geomID in static scene)
    std::array<float, 9> R_WB{1, 0, 0, 0, 1, 0, 0, 0, 1};
  };

  void rebuildStatic(const SceneGeometry& scene);
  void rebuildStructure(const SceneGeometry& scene);
  unsigned createSlot(const SceneBody& body);
  void releaseSlot(unsigned slot);
  void setInstancePose(unsigned slot, const Eigen::Isometry3d& X_WB);
  // Adds the triangles of `shape` placed at X_RS (R = the scene's frame) to `rtc_scene`.
  void addShape(RTCScene rtc_scene, const Shape& shape, const Eigen::Isometry3d& X_RS,
                unsigned geom_id);

  RTCDevice device_ = nullptr;
  RTCScene static_scene_ = nullptr;
  RTCGeometry static_instance_ = nullptr;
  RTCScene top_all_ = nullptr;
  RTCScene top_no_robot_ = nullptr;
  std::vector<Slot> slots_;
  std::vector<unsigned> slot_of_index_;  // SceneGeometry body index -> slot (0 = static)
  std::vector<std::pair<int, std::uint64_t>> static_signature_;
  std::unordered_map<int, unsigned> slot_of_id_;
  std::uint64_t structure_version_ = 0;
  bool synced_once_ = false;
  std::uint64_t static_builds_ = 0;
  std::uint64_t instance_commits_ = 0;
  std::uint64_t child_builds_ = 0;
  std::size_t triangle_count_ = 0;
};

/// sRGB [0,1] -> linear light.
LinearRgb toLinear(const Rgb& srgb);

}  // namespace evb::sim
