// The Embree mirror of a SceneGeometry: tessellation of boxes and cylinders, the static scene, the
// instanced moving bodies and the incremental sync by pose_version / structure_version.
#include "sim/embree_scene.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace evb::sim {
namespace {

std::shared_ptr<spdlog::logger> logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto existing = spdlog::get("sim.sensors");
    return existing ? existing : spdlog::default_logger()->clone("sim.sensors");
  }();
  return instance;
}

void deviceError(void* /*user*/, RTCError code, const char* message) {
  logger()->error("embree error {}: {}", static_cast<int>(code), message ? message : "");
}

float srgbToLinear(float c) {
  c = std::clamp(c, 0.f, 1.f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

// Triangles of a shape in its own frame S, counter-clockwise seen from outside.
void tessellate(const Shape& shape, std::vector<Eigen::Vector3f>& vertices,
                std::vector<Eigen::Vector3i>& triangles) {
  vertices.clear();
  triangles.clear();
  switch (shape.kind) {
    case Shape::Kind::kBox: {
      const Eigen::Vector3f h = shape.half_extents_m.cast<float>();
      for (int i = 0; i < 8; ++i) {
        vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                              (i & 4) ? h.z() : -h.z());
      }
      // Each face as two triangles, outward normals.
      const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                               {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
      for (const auto& f : faces) {
        triangles.emplace_back(f[0], f[1], f[2]);
        triangles.emplace_back(f[0], f[2], f[3]);
      }
      break;
    }
    case Shape::Kind::kCylinder: {
      const int n = EmbreeScene::kCylinderSegments;
      const float r = static_cast<float>(shape.radius_m);
      const float hz = static_cast<float>(0.5 * shape.length_m);
      for (int i = 0; i < n; ++i) {
        const float a = 2.f * std::numbers::pi_v<float> * static_cast<float>(i) / n;
        vertices.emplace_back(r * std::cos(a), r * std::sin(a), -hz);
        vertices.emplace_back(r * std::cos(a), r * std::sin(a), hz);
      }
      const int bottom = 2 * n;
      const int top = 2 * n + 1;
      vertices.emplace_back(0.f, 0.f, -hz);
      vertices.emplace_back(0.f, 0.f, hz);
      for (int i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
        triangles.emplace_back(b0, b1, t1);
        triangles.emplace_back(b0, t1, t0);
        triangles.emplace_back(bottom, b1, b0);
        triangles.emplace_back(top, t0, t1);
      }
      break;
    }
    case Shape::Kind::kMesh:
      if (shape.mesh) {
        vertices = shape.mesh->vertices;
        triangles = shape.mesh->triangles;
      }
      break;
  }
}

std::array<float, 9> rowMajorRotation(const Eigen::Isometry3d& X) {
  std::array<float, 9> R{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R[3 * r + c] = static_cast<float>(X.linear()(r, c));
  }
  return R;
}

}  // namespace

LinearRgb toLinear(const Rgb& srgb) {
  return {srgbToLinear(srgb.r), srgbToLinear(srgb.g), srgbToLinear(srgb.b)};
}

EmbreeScene::EmbreeScene(bool context_filter) {
  // One build thread: the builds that recur are the top-level scenes' commits on every sync (a few
  // dozen instances, microseconds), and Embree's own TBB workers left spinning after each commit
  // took the cores from the camera's render threads (0.5 ms less CPU per synced frame,
  // docs/benchmarks.md). The static scene's one-off build gets slower.
  device_ = rtcNewDevice("threads=1");
  if (device_ == nullptr) {
    throw std::runtime_error("embree: rtcNewDevice failed (error " +
                             std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  }
  rtcSetDeviceErrorFunction(device_, &deviceError, nullptr);
  static_scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(static_scene_, RTC_BUILD_QUALITY_HIGH);
  if (context_filter) rtcSetSceneFlags(static_scene_, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcCommitScene(static_scene_);
  for (RTCScene* top : {&top_all_, &top_no_robot_}) {
    *top = rtcNewScene(device_);
    // Few instances that move every frame: a fast rebuild beats a high-quality one.
    rtcSetSceneFlags(*top, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(*top, RTC_BUILD_QUALITY_LOW);
  }
  static_instance_ = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(static_instance_, static_scene_);
  const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};  // 4 columns of 3
  rtcSetGeometryTransform(static_instance_, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
  rtcCommitGeometry(static_instance_);
  rtcAttachGeometryByID(top_all_, static_instance_, 0);
  rtcAttachGeometryByID(top_no_robot_, static_instance_, 0);
  slots_.resize(1);
  slots_[0].used = true;
  rtcCommitScene(top_all_);
  rtcCommitScene(top_no_robot_);
}

EmbreeScene::~EmbreeScene() {
  for (unsigned s = 1; s < slots_.size(); ++s) {
    if (slots_[s].used) releaseSlot(s);
  }
  rtcReleaseGeometry(static_instance_);
  rtcReleaseScene(top_all_);
  rtcReleaseScene(top_no_robot_);
  rtcReleaseScene(static_scene_);
  rtcReleaseDevice(device_);
}

void EmbreeScene::addShape(RTCScene rtc_scene, const Shape& shape, const Eigen::Isometry3d& X_RS,
                           unsigned geom_id) {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  tessellate(shape, vertices, triangles);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices.size()));
  const Eigen::Isometry3f X = X_RS.cast<float>();
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector3f p = X * vertices[i];
    vb[3 * i] = p.x();
    vb[3 * i + 1] = p.y();
    vb[3 * i + 2] = p.z();
  }
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0,
                                                            RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                            triangles.size()));
  const int vertex_count = static_cast<int>(vertices.size());
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int index = triangles[i][k];
      if (index < 0 || index >= vertex_count) {
        rtcReleaseGeometry(geometry);
        throw std::invalid_argument("sensors: mesh triangle " + std::to_string(i) +
                                    " indexes vertex " + std::to_string(index) + " of " +
                                    std::to_string(vertex_count));
      }
      ib[3 * i + k] = static_cast<unsigned>(index);
    }
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometryByID(rtc_scene, geometry, geom_id);
  rtcReleaseGeometry(geometry);
  triangle_count_ += triangles.size();
}

void EmbreeScene::rebuildStatic(const SceneGeometry& scene) {
  Slot& slot = slots_[0];
  for (unsigned g = 0; g < slot.targets.size(); ++g) rtcDetachGeometry(static_scene_, g);
  slot.targets.clear();
  static_signature_.clear();
  for (const SceneBody& body : scene.bodies) {
    if (body.kind != BodyKind::kStatic) continue;
    static_signature_.emplace_back(body.id, body.pose_version);
    for (const Shape& shape : body.shapes) {
      addShape(static_scene_, shape, body.X_WB * shape.X_BS,
               static_cast<unsigned>(slot.targets.size()));
      slot.targets.push_back({body.id, toLinear(shape.color)});
    }
  }
  rtcCommitScene(static_scene_);
  rtcCommitGeometry(static_instance_);
  ++static_builds_;
}

unsigned EmbreeScene::createSlot(const SceneBody& body) {
  unsigned s = 1;
  while (s < slots_.size() && slots_[s].used) ++s;
  if (s == slots_.size()) slots_.emplace_back();
  Slot& slot = slots_[s];
  slot = Slot{};
  slot.used = true;
  slot.body_id = body.id;
  slot.kind = body.kind;
  slot.child = rtcNewScene(device_);
  rtcSetSceneBuildQuality(slot.child, RTC_BUILD_QUALITY_HIGH);
  for (const Shape& shape : body.shapes) {
    addShape(slot.child, shape, shape.X_BS, static_cast<unsigned>(slot.targets.size()));
    slot.targets.push_back({body.id, toLinear(shape.color)});
  }
  rtcCommitScene(slot.child);
  ++child_builds_;
  slot.instance = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(slot.instance, slot.child);
  slot.pose_version = body.pose_version;
  setInstancePose(s, body.X_WB);
  rtcAttachGeometryByID(top_all_, slot.instance, s);
  if (body.kind != BodyKind::kRobot) rtcAttachGeometryByID(top_no_robot_, slot.instance, s);
  slot_of_id_[body.id] = s;
  return s;
}

void EmbreeScene::releaseSlot(unsigned s) {
  Slot& slot = slots_[s];
  rtcDetachGeometry(top_all_, s);
  if (slot.kind != BodyKind::kRobot) rtcDetachGeometry(top_no_robot_, s);
  rtcReleaseGeometry(slot.instance);
  rtcReleaseScene(slot.child);
  slot_of_id_.erase(slot.body_id);
  slot = Slot{};
}

void EmbreeScene::setInstancePose(unsigned s, const Eigen::Isometry3d& X_WB) {
  Slot& slot = slots_[s];
  float m[12];
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) m[3 * c + r] = static_cast<float>(X_WB.matrix()(r, c));
  }
  rtcSetGeometryTransform(slot.instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m);
  rtcCommitGeometry(slot.instance);
  slot.R_WB = rowMajorRotation(X_WB);
  ++instance_commits_;
}

void EmbreeScene::rebuildStructure(const SceneGeometry& scene) {
  // Keep the mirrors of bodies that still exist (their shapes never change), drop the others.
  std::unordered_map<int, const SceneBody*> present;
  for (const SceneBody& body : scene.bodies) {
    if (body.kind != BodyKind::kStatic) present[body.id] = &body;
  }
  for (unsigned s = 1; s < slots_.size(); ++s) {
    if (!slots_[s].used) continue;
    auto it = present.find(slots_[s].body_id);
    if (it == present.end() || it->second->kind != slots_[s].kind) releaseSlot(s);
  }
  slot_of_index_.assign(scene.bodies.size(), 0);
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    const SceneBody& body = scene.bodies[i];
    if (body.kind == BodyKind::kStatic) continue;
    auto it = slot_of_id_.find(body.id);
    slot_of_index_[i] = it != slot_of_id_.end() ? it->second : createSlot(body);
  }
  structure_version_ = scene.structure_version;
}

void EmbreeScene::sync(const SceneGeometry& scene) {
  bool structure_changed = !synced_once_ || scene.structure_version != structure_version_ ||
                           slot_of_index_.size() != scene.bodies.size();
  if (!structure_changed) {
    // Guard against a caller that reorders bodies without bumping structure_version.
    for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
      const unsigned s = slot_of_index_[i];
      if ((s == 0) != (scene.bodies[i].kind == BodyKind::kStatic) ||
          (s != 0 && slots_[s].body_id != scene.bodies[i].id)) {
        structure_changed = true;
        break;
      }
    }
  }
  bool top_all_dirty = false;
  bool top_no_robot_dirty = false;
  if (structure_changed) {
    rebuildStructure(scene);
    top_all_dirty = top_no_robot_dirty = true;
  }
  // The static scene is rebuilt only if its bodies or their poses changed (normally never).
  std::size_t static_index = 0;
  bool static_changed = !synced_once_;
  for (const SceneBody& body : scene.bodies) {
    if (body.kind != BodyKind::kStatic) continue;
    if (static_index >= static_signature_.size() ||
        static_signature_[static_index] != std::make_pair(body.id, body.pose_version)) {
      static_changed = true;
    }
    ++static_index;
  }
  if (static_index != static_signature_.size()) static_changed = true;
  if (static_changed) {
    rebuildStatic(scene);
    top_all_dirty = top_no_robot_dirty = true;
  }
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    const unsigned s = slot_of_index_[i];
    if (s == 0) continue;
    const SceneBody& body = scene.bodies[i];
    Slot& slot = slots_[s];
    if (slot.pose_version == body.pose_version && !structure_changed) continue;
    if (slot.pose_version != body.pose_version) {
      slot.pose_version = body.pose_version;
      setInstancePose(s, body.X_WB);
    }
    top_all_dirty = true;
    if (slot.kind != BodyKind::kRobot) top_no_robot_dirty = true;
  }
  if (top_all_dirty) rtcCommitScene(top_all_);
  if (top_no_robot_dirty) rtcCommitScene(top_no_robot_);
  synced_once_ = true;
}

}  // namespace evb::sim
