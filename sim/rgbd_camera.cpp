// RGB-D rendering: 4x4 pixel packets traced with rtcIntersect16 (coherent), bands of 4 rows shared
// out to the worker pool, Lambertian shading in linear light, depth noise per packet stream.
#include "sim/rgbd_camera.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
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

  void fill(RTCRayHit16& rh, int valid[16], int u0, int v0) const {
    for (int k = 0; k < 16; ++k) {
      const int u = u0 + (k & 3);
      const int v = v0 + (k >> 2);
      valid[k] = (u < width && v < height) ? -1 : 0;
      const float xc = (static_cast<float>(u) - cx) * fx_inv;
      const float yc = (static_cast<float>(v) - cy) * fy_inv;
      rh.ray.org_x[k] = ox;
      rh.ray.org_y[k] = oy;
      rh.ray.org_z[k] = oz;
      rh.ray.dir_x[k] = c2[0] + xc * c0[0] + yc * c1[0];
      rh.ray.dir_y[k] = c2[1] + xc * c0[1] + yc * c1[1];
      rh.ray.dir_z[k] = c2[2] + xc * c0[2] + yc * c1[2];
      rh.ray.tnear[k] = 0.f;
      rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
      rh.ray.time[k] = 0.f;
      rh.ray.mask[k] = 0xFFFFFFFFu;
      rh.ray.id[k] = static_cast<unsigned>(k);
      rh.ray.flags[k] = 0;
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

RgbdCamera::RgbdCamera(const RgbdCameraOptions& options) : impl_(std::make_unique<Impl>(options)) {
  const CameraIntrinsics& in = options.intrinsics;
  if (in.width <= 0 || in.height <= 0 || in.fx <= 0 || in.fy <= 0) {
    throw std::invalid_argument("RgbdCamera: intrinsics need positive width, height, fx and fy");
  }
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
  const float lx = static_cast<float>(o.light_dir_W.normalized().x());
  const float ly = static_cast<float>(o.light_dir_W.normalized().y());
  const float lz = static_cast<float>(o.light_dir_W.normalized().z());
  const float ambient = static_cast<float>(o.ambient);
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

  const std::function<void(int)> band_job = [&](int band) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    const int v0 = band * kTile;
    // One noise stream per band: the same pixels get the same noise whatever thread renders them.
    GaussianSource gauss(seed, frame_number, static_cast<std::uint64_t>(band));
    struct {
      unsigned inst = RTC_INVALID_GEOMETRY_ID - 1, geom = RTC_INVALID_GEOMETRY_ID - 1, prim = 0;
      std::uint8_t rgb[3] = {0, 0, 0};
      std::int32_t body_id = -1;
    } last;
    for (int tx = 0; tx < tiles_x; ++tx) {
      const int u0 = tx * kTile;
      rays.fill(rh, valid, u0, v0);
      rtcIntersect16(valid, rtc_scene, &context, &rh);
      for (int k = 0; k < 16; ++k) {
        if (valid[k] == 0) continue;
        const int u = u0 + (k & 3);
        const int v = v0 + (k >> 2);
        const std::size_t p = static_cast<std::size_t>(v) * in.width + u;
        const unsigned inst = rh.hit.instID[0][k];
        const unsigned geom = rh.hit.geomID[k];
        const unsigned prim = rh.hit.primID[k];
        // Flat shading: every pixel on one triangle (seen from one side) has the same colour, and
        // neighbouring pixels mostly hit the same triangle, so reuse the last result.
        if (geom != last.geom || prim != last.prim || inst != last.inst) {
          last.inst = inst;
          last.geom = geom;
          last.prim = prim;
          const EmbreeScene::HitTarget* target =
              geom == RTC_INVALID_GEOMETRY_ID ? nullptr : scene.target(inst, geom);
          if (target == nullptr) {
            last.rgb[0] = bg[0];
            last.rgb[1] = bg[1];
            last.rgb[2] = bg[2];
            last.body_id = -1;
          } else {
            // Object-space geometric normal to W, turned to face the camera.
            const std::array<float, 9>& R = scene.rotation(inst);
            const float gx = rh.hit.Ng_x[k], gy = rh.hit.Ng_y[k], gz = rh.hit.Ng_z[k];
            float nx = R[0] * gx + R[1] * gy + R[2] * gz;
            float ny = R[3] * gx + R[4] * gy + R[5] * gz;
            float nz = R[6] * gx + R[7] * gy + R[8] * gz;
            const float facing = nx * rh.ray.dir_x[k] + ny * rh.ray.dir_y[k] + nz * rh.ray.dir_z[k];
            const float inv_len =
                (facing > 0.f ? -1.f : 1.f) / std::sqrt(nx * nx + ny * ny + nz * nz);
            nx *= inv_len;
            ny *= inv_len;
            nz *= inv_len;
            const float lambert = std::max(0.f, nx * lx + ny * ly + nz * lz);
            const float shade = ambient + (1.f - ambient) * lambert;
            last.rgb[0] = srgb(target->color.r * shade);
            last.rgb[1] = srgb(target->color.g * shade);
            last.rgb[2] = srgb(target->color.b * shade);
            last.body_id = target->body_id;
          }
        }
        rgb[3 * p] = last.rgb[0];
        rgb[3 * p + 1] = last.rgb[1];
        rgb[3 * p + 2] = last.rgb[2];
        if (ids) ids[p] = last.body_id;
        if (geom == RTC_INVALID_GEOMETRY_ID) {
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
