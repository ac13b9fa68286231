// RGB-D rendering: 4x4 pixel packets traced with rtcIntersect16 (coherent), bands of 4 rows shared
// out to the worker pool, Lambertian shading in linear light (per pixel from the lights, with one
// rtcOccluded16 shadow packet per tile, or flat per triangle), depth noise per packet stream.
#include "sim/rgbd_camera.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

#include "sim/embree_scene.h"
#include "sim/sensors_noise.h"
#include "sim/sensors_worker_pool.h"

namespace evb::sim {
namespace {

constexpr int kTile = 4;  // 4x4 pixels = one 16-ray packet

// Linear light [0, 1] -> 8-bit sRGB, tabulated.
struct SrgbTable {
  static constexpr int kSize = 4096;
  std::array<std::uint8_t, kSize> table{};
  SrgbTable() {
    for (int i = 0; i < kSize; ++i) {
      const double c = static_cast<double>(i) / (kSize - 1);
      const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
      table[i] = static_cast<std::uint8_t>(std::lround(std::clamp(s, 0.0, 1.0) * 255.0));
    }
  }
  std::uint8_t operator()(float linear) const {
    const int i = static_cast<int>(linear * (kSize - 1) + 0.5f);
    return table[std::clamp(i, 0, kSize - 1)];
  }
};

const SrgbTable& srgbTable() {
  static const SrgbTable table;
  return table;
}

// The packet's rays for the pixels (u0..u0+3, v0..v0+3) from camera pose (p, R columns).
struct CameraRays {
  float ox, oy, oz;
  float c0[3], c1[3], c2[3];  // columns of R_WC
  float fx_inv, fy_inv, cx, cy;
  int width, height;

  // The fields that stay the same for every packet (Embree only writes tfar and the hit).
  void fillConstant(RTCRayHit16& rh) const {
    for (int k = 0; k < 16; ++k) {
      rh.ray.org_x[k] = ox;
      rh.ray.org_y[k] = oy;
      rh.ray.org_z[k] = oz;
      rh.ray.tnear[k] = 0.f;
      rh.ray.time[k] = 0.f;
      rh.ray.mask[k] = 0xFFFFFFFFu;
      rh.ray.id[k] = static_cast<unsigned>(k);
      rh.ray.flags[k] = 0;
    }
  }

  // The packet's directions, tfar and hit for pixels (u0..u0+3, v0..v0+3), after fillConstant().
  void fill(RTCRayHit16& rh, int valid[16], int u0, int v0) const {
    for (int k = 0; k < 16; ++k) {
      const int u = u0 + (k & 3);
      const int v = v0 + (k >> 2);
      valid[k] = (u < width && v < height) ? -1 : 0;
      const float xc = (static_cast<float>(u) - cx) * fx_inv;
      const float yc = (static_cast<float>(v) - cy) * fy_inv;
      rh.ray.dir_x[k] = c2[0] + xc * c0[0] + yc * c1[0];
      rh.ray.dir_y[k] = c2[1] + xc * c0[1] + yc * c1[1];
      rh.ray.dir_z[k] = c2[2] + xc * c0[2] + yc * c1[2];
      rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
  }
};

CameraRays makeRays(const CameraIntrinsics& in, const Eigen::Isometry3d& X_WC) {
  CameraRays rays{};
  rays.ox = static_cast<float>(X_WC.translation().x());
  rays.oy = static_cast<float>(X_WC.translation().y());
  rays.oz = static_cast<float>(X_WC.translation().z());
  for (int r = 0; r < 3; ++r) {
    rays.c0[r] = static_cast<float>(X_WC.linear()(r, 0));
    rays.c1[r] = static_cast<float>(X_WC.linear()(r, 1));
    rays.c2[r] = static_cast<float>(X_WC.linear()(r, 2));
  }
  rays.fx_inv = static_cast<float>(1.0 / in.fx);
  rays.fy_inv = static_cast<float>(1.0 / in.fy);
  rays.cx = static_cast<float>(in.cx);
  rays.cy = static_cast<float>(in.cy);
  rays.width = in.width;
  rays.height = in.height;
  return rays;
}

// The flat renderer's fixed light (the direction towards it) and ambient share.
const Eigen::Vector3f kFlatLight = Eigen::Vector3d(0.35, -0.5, 1.0).normalized().cast<float>();
constexpr float kFlatAmbient = 0.3f;

// Shadow rays start this far off the surface (along its normal, on the lit side) so they do not
// hit the triangle they leave: well above float rounding at workshop coordinates (~1e-6 m) and
// well below the thinnest part (a few mm).
constexpr float kShadowOffset_m = 2e-4f;

// The shaded renderer's lights for one frame, in float. Directional lights without shadows light a
// triangle uniformly, so their sum is cached per triangle; point lights vary across it.
struct FrameLights {
  float ambient = 0.f;
  float exposure = 1.f;
  int points = 0;
  float point_p[kMaxLights][3] = {};
  float point_i[kMaxLights] = {};
  int directionals = 0;
  float dir_l[kMaxLights][3] = {};  // towards the light, unit
  float dir_i[kMaxLights] = {};
  // The one light that casts shadows, if any.
  bool shadow = false;
  bool shadow_point = false;
  float shadow_v[3] = {};  // point: position; directional: towards the light, unit
  float shadow_i = 0.f;

  explicit FrameLights(const Lighting& lighting)
      : ambient(static_cast<float>(lighting.ambient)),
        exposure(static_cast<float>(lighting.exposure)) {
    for (const Light& light : lighting.lights) {
      const bool point = light.kind == Light::Kind::kPoint;
      const Eigen::Vector3d v_d =
          point ? light.position_W : Eigen::Vector3d(-light.direction_W.normalized());
      const Eigen::Vector3f v = v_d.cast<float>();
      const auto i = static_cast<float>(light.intensity);
      if (light.shadows) {
        shadow = true;
        shadow_point = point;
        shadow_i = i;
        for (int a = 0; a < 3; ++a) shadow_v[a] = v[a];
      } else if (point) {
        for (int a = 0; a < 3; ++a) point_p[points][a] = v[a];
        point_i[points++] = i;
      } else {
        for (int a = 0; a < 3; ++a) dir_l[directionals][a] = v[a];
        dir_i[directionals++] = i;
      }
    }
  }

  // Irradiance from the unshadowed directional lights on a surface with unit normal n.
  float directional(const float n[3]) const {
    float e = 0.f;
    for (int j = 0; j < directionals; ++j) {
      e += dir_i[j] * std::max(0.f, n[0] * dir_l[j][0] + n[1] * dir_l[j][1] + n[2] * dir_l[j][2]);
    }
    return e;
  }
};

// What the shading needs of one hit triangle: unit normal in W turned towards the camera, the
// linear colour, the body and (shaded) the cached irradiance or (flat) the finished colour.
struct TriangleShade {
  unsigned inst = RTC_INVALID_GEOMETRY_ID - 1, geom = RTC_INVALID_GEOMETRY_ID - 1, prim = 0;
  bool hit = false;
  float n[3] = {0.f, 0.f, 0.f};
  LinearRgb color;
  float uniform_e = 0.f;  // shaded: ambient + unshadowed directional lights
  std::uint8_t rgb[3] = {0, 0, 0};
  std::int32_t body_id = -1;
};

}  // namespace

struct RgbdCamera::Impl {
  RgbdCameraOptions options;
  WorkerPool pool;
  std::uint64_t frames = 0;

  explicit Impl(const RgbdCameraOptions& o)
      : options(o),
        pool(o.threads > 0 ? o.threads
                           : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))) {}
};

RgbdCamera::RgbdCamera(const RgbdCameraOptions& options) {
  const CameraIntrinsics& in = options.intrinsics;
  if (in.width <= 0 || in.height <= 0 || in.fx <= 0 || in.fy <= 0) {
    throw std::invalid_argument("RgbdCamera: intrinsics need positive width, height, fx and fy");
  }
  if (const std::string problem = lightingProblem(options.lighting); !problem.empty()) {
    throw std::invalid_argument("RgbdCamera: lighting/" + problem);
  }
  impl_ = std::make_unique<Impl>(options);
}

RgbdCamera::~RgbdCamera() = default;

const RgbdCameraOptions& RgbdCamera::options() const { return impl_->options; }
int RgbdCamera::threadCount() const { return impl_->pool.threadCount(); }
std::uint64_t RgbdCamera::framesRendered() const { return impl_->frames; }

void RgbdCamera::render(const EmbreeScene& scene, const Eigen::Isometry3d& X_WC, double time_s,
                        RgbdFrame& frame, std::vector<std::int32_t>* body_ids) {
  const RgbdCameraOptions& o = impl_->options;
  const CameraIntrinsics& in = o.intrinsics;
  const std::size_t pixels = static_cast<std::size_t>(in.width) * in.height;
  frame.frame_number = ++impl_->frames;
  frame.time_s = time_s;
  frame.intrinsics = in;
  frame.X_WC_true = X_WC;
  frame.rgb.resize(3 * pixels);
  frame.depth_m.resize(pixels);
  if (body_ids != nullptr) body_ids->resize(pixels);

  const CameraRays rays = makeRays(in, X_WC);
  const bool shaded = o.lighting.shading == Shading::kShaded;
  const FrameLights lights(o.lighting);
  const float min_depth = static_cast<float>(in.min_depth_m);
  const float max_depth = static_cast<float>(in.max_depth_m);
  const float noise_coeff = o.noise ? static_cast<float>(o.depth_noise_coeff) : 0.f;
  const SrgbTable& srgb = srgbTable();
  const std::uint8_t bg[3] = {srgb(toLinear(o.background).r), srgb(toLinear(o.background).g),
                              srgb(toLinear(o.background).b)};
  const int tiles_x = (in.width + kTile - 1) / kTile;
  const int bands = (in.height + kTile - 1) / kTile;
  RTCScene rtc_scene = scene.allScene();
  std::uint8_t* rgb = frame.rgb.data();
  float* depth = frame.depth_m.data();
  std::int32_t* ids = body_ids != nullptr ? body_ids->data() : nullptr;
  const std::uint64_t frame_number = frame.frame_number;
  const std::uint64_t seed = o.seed;

  // Resolves the triangle hit by lane k into `tri` (kept while neighbours hit the same one).
  const auto resolve = [&](const RTCRayHit16& rh, int k, TriangleShade& tri) {
    const unsigned inst = rh.hit.instID[0][k];
    const unsigned geom = rh.hit.geomID[k];
    const unsigned prim = rh.hit.primID[k];
    if (geom == tri.geom && prim == tri.prim && inst == tri.inst) return;
    tri.inst = inst;
    tri.geom = geom;
    tri.prim = prim;
    const EmbreeScene::HitTarget* target =
        geom == RTC_INVALID_GEOMETRY_ID ? nullptr : scene.target(inst, geom);
    tri.hit = target != nullptr;
    if (!tri.hit) {
      for (int c = 0; c < 3; ++c) tri.rgb[c] = bg[c];
      tri.body_id = -1;
      return;
    }
    // Object-space geometric normal to W, turned to face the camera.
    const std::array<float, 9>& R = scene.rotation(inst);
    const float gx = rh.hit.Ng_x[k], gy = rh.hit.Ng_y[k], gz = rh.hit.Ng_z[k];
    float nx = R[0] * gx + R[1] * gy + R[2] * gz;
    float ny = R[3] * gx + R[4] * gy + R[5] * gz;
    float nz = R[6] * gx + R[7] * gy + R[8] * gz;
    const float facing = nx * rh.ray.dir_x[k] + ny * rh.ray.dir_y[k] + nz * rh.ray.dir_z[k];
    const float inv_len = (facing > 0.f ? -1.f : 1.f) / std::sqrt(nx * nx + ny * ny + nz * nz);
    tri.n[0] = nx * inv_len;
    tri.n[1] = ny * inv_len;
    tri.n[2] = nz * inv_len;
    tri.color = target->color;
    tri.body_id = target->body_id;
    if (shaded) {
      tri.uniform_e = lights.ambient + lights.directional(tri.n);
    } else {
      // Flat shading: every pixel on one triangle (seen from one side) has the same colour.
      const float lambert = std::max(
          0.f, tri.n[0] * kFlatLight[0] + tri.n[1] * kFlatLight[1] + tri.n[2] * kFlatLight[2]);
      const float shade = kFlatAmbient + (1.f - kFlatAmbient) * lambert;
      tri.rgb[0] = srgb(tri.color.r * shade);
      tri.rgb[1] = srgb(tri.color.g * shade);
      tri.rgb[2] = srgb(tri.color.b * shade);
    }
  };

  const std::function<void(int)> band_job = [&](int band) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    // Shadow rays converge on the lamp from all over the tile's surface: Embree 3.13's coherent
    // packet traversal never returned on such packets (rtcOccluded16 spun), so they are traced
    // with the default (incoherent) context.
    RTCIntersectContext shadow_context;
    rtcInitIntersectContext(&shadow_context);
    alignas(64) RTCRayHit16 rh;
    alignas(64) RTCRay16 shadow_rays;
    alignas(64) int valid[16];
    alignas(64) int shadow_valid[16];
    float irradiance[16];  // shaded: all but the shadow light
    float shadow_e[16];    // shaded: what the shadow light adds if nothing blocks it
    LinearRgb albedo[16];
    const int v0 = band * kTile;
    // One noise stream per band: the same pixels get the same noise whatever thread renders them.
    GaussianSource gauss(seed, frame_number, static_cast<std::uint64_t>(band));
    TriangleShade tri;  // neighbouring pixels mostly hit the same triangle
    rays.fillConstant(rh);
    for (int k = 0; k < 16; ++k) {
      shadow_rays.tnear[k] = 0.f;
      shadow_rays.time[k] = 0.f;
      shadow_rays.mask[k] = 0xFFFFFFFFu;
      shadow_rays.id[k] = static_cast<unsigned>(k);
      shadow_rays.flags[k] = 0;
    }
    for (int tx = 0; tx < tiles_x; ++tx) {
      const int u0 = tx * kTile;
      rays.fill(rh, valid, u0, v0);
      rtcIntersect16(valid, rtc_scene, &context, &rh);
      bool any_shadow_ray = false;
      for (int k = 0; k < 16; ++k) {
        shadow_valid[k] = 0;
        if (valid[k] == 0) continue;
        const int u = u0 + (k & 3);
        const int v = v0 + (k >> 2);
        const std::size_t p = static_cast<std::size_t>(v) * in.width + u;
        resolve(rh, k, tri);
        if (ids) ids[p] = tri.body_id;
        if (!shaded || !tri.hit) {
          rgb[3 * p] = tri.rgb[0];
          rgb[3 * p + 1] = tri.rgb[1];
          rgb[3 * p + 2] = tri.rgb[2];
          irradiance[k] = -1.f;  // colour done
        } else {
          // The hit point; the ray direction is not unit, t is the depth.
          const float t = rh.ray.tfar[k];
          const float px = rh.ray.org_x[k] + t * rh.ray.dir_x[k];
          const float py = rh.ray.org_y[k] + t * rh.ray.dir_y[k];
          const float pz = rh.ray.org_z[k] + t * rh.ray.dir_z[k];
          float e = tri.uniform_e;
          for (int j = 0; j < lights.points; ++j) {
            const float lx = lights.point_p[j][0] - px, ly = lights.point_p[j][1] - py,
                        lz = lights.point_p[j][2] - pz;
            const float c = tri.n[0] * lx + tri.n[1] * ly + tri.n[2] * lz;
            if (c <= 0.f) continue;
            const float d2 = lx * lx + ly * ly + lz * lz;
            e += lights.point_i[j] * c / (d2 * std::sqrt(d2));  // I cos / d^2
          }
          irradiance[k] = e;
          albedo[k] = tri.color;
          shadow_e[k] = 0.f;
          if (lights.shadow) {
            float lx, ly, lz, e_s, tfar;
            if (lights.shadow_point) {
              lx = lights.shadow_v[0] - px;
              ly = lights.shadow_v[1] - py;
              lz = lights.shadow_v[2] - pz;
              const float d2 = lx * lx + ly * ly + lz * lz;
              const float c = tri.n[0] * lx + tri.n[1] * ly + tri.n[2] * lz;
              e_s = c > 0.f ? lights.shadow_i * c / (d2 * std::sqrt(d2)) : 0.f;
              tfar = 1.f;  // the direction reaches the lamp at t = 1
            } else {
              lx = lights.shadow_v[0];
              ly = lights.shadow_v[1];
              lz = lights.shadow_v[2];
              e_s = lights.shadow_i * std::max(0.f, tri.n[0] * lx + tri.n[1] * ly + tri.n[2] * lz);
              tfar = std::numeric_limits<float>::infinity();
            }
            if (e_s > 0.f) {
              shadow_e[k] = e_s;
              shadow_valid[k] = -1;
              any_shadow_ray = true;
              shadow_rays.org_x[k] = px + kShadowOffset_m * tri.n[0];
              shadow_rays.org_y[k] = py + kShadowOffset_m * tri.n[1];
              shadow_rays.org_z[k] = pz + kShadowOffset_m * tri.n[2];
              shadow_rays.dir_x[k] = lx;
              shadow_rays.dir_y[k] = ly;
              shadow_rays.dir_z[k] = lz;
              shadow_rays.tfar[k] = tfar;
            }
          }
        }
        if (!tri.hit) {
          depth[p] = 0.f;
          continue;
        }
        // The ray direction has z = 1 in C, so the hit distance t is the depth z.
        float z = rh.ray.tfar[k];
        if (z < min_depth || z > max_depth) {
          depth[p] = 0.f;
          continue;
        }
        if (noise_coeff > 0.f) {
          z += noise_coeff * z * z * gauss.next();
          if (z < min_depth || z > max_depth) z = 0.f;
        }
        depth[p] = z;
      }
      if (!shaded) continue;
      // Embree sets tfar to -inf for the rays that something blocks.
      if (any_shadow_ray) {
        rtcOccluded16(shadow_valid, rtc_scene, &shadow_context, &shadow_rays);
      }
      for (int k = 0; k < 16; ++k) {
        if (valid[k] == 0 || irradiance[k] < 0.f) continue;
        float e = irradiance[k];
        if (shadow_valid[k] != 0 && shadow_rays.tfar[k] >= 0.f) e += shadow_e[k];
        e *= lights.exposure;
        const std::size_t p = static_cast<std::size_t>(v0 + (k >> 2)) * in.width + u0 + (k & 3);
        rgb[3 * p] = srgb(albedo[k].r * e);
        rgb[3 * p + 1] = srgb(albedo[k].g * e);
        rgb[3 * p + 2] = srgb(albedo[k].b * e);
      }
    }
  };
  impl_->pool.run(bands, band_job);
}

std::size_t RgbdCamera::traceBare(const EmbreeScene& scene, const Eigen::Isometry3d& X_WC) {
  const CameraIntrinsics& in = impl_->options.intrinsics;
  const CameraRays rays = makeRays(in, X_WC);
  const int tiles_x = (in.width + kTile - 1) / kTile;
  const int bands = (in.height + kTile - 1) / kTile;
  RTCScene rtc_scene = scene.allScene();
  std::atomic<std::size_t> hits{0};
  const std::function<void(int)> band_job = [&](int band) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    std::size_t band_hits = 0;
    rays.fillConstant(rh);
    for (int tx = 0; tx < tiles_x; ++tx) {
      rays.fill(rh, valid, tx * kTile, band * kTile);
      rtcIntersect16(valid, rtc_scene, &context, &rh);
      for (int k = 0; k < 16; ++k) band_hits += rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    }
    hits.fetch_add(band_hits, std::memory_order_relaxed);
  };
  impl_->pool.run(bands, band_job);
  return hits.load();
}

}  // namespace evb::sim
