// The occupancy map by ray casting: (1) a vertical ray up from each sub-sample point of the slice
// whose first hit is a back face means the point is inside a solid; (2) rays along every row and
// column of sub-samples mark the cells where they cross a surface, which catches walls thinner
// than a cell. Both through the Embree mirror of the static scene.
#include "sim/occupancy_map_builder.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <vector>

#include "sim/embree_scene.h"

namespace evb::sim {
namespace {

RTCRayHit makeRay(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear, float tfar) {
  RTCRayHit rh{};
  rh.ray.org_x = o.x();
  rh.ray.org_y = o.y();
  rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

// Collects every surface crossing along a ray (the filter rejects each hit so traversal goes on),
// so that touching faces of neighbouring boxes are all counted whatever order Embree finds them in.
struct CollectContext {
  RTCIntersectContext context;  // first member: Embree passes &context back to the filter
  struct Crossing {
    float t;
    unsigned geom_id;
    int exit;  // +1 leaving a solid (normal along the ray), -1 entering it
  };
  std::vector<Crossing> crossings;
};

void collectFilter(const RTCFilterFunctionNArguments* args) {
  auto* collect = reinterpret_cast<CollectContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const float t = RTCRayN_tfar(args->ray, args->N, i);
    const float ng_dot_dir =
        RTCHitN_Ng_x(args->hit, args->N, i) * RTCRayN_dir_x(args->ray, args->N, i) +
        RTCHitN_Ng_y(args->hit, args->N, i) * RTCRayN_dir_y(args->ray, args->N, i) +
        RTCHitN_Ng_z(args->hit, args->N, i) * RTCRayN_dir_z(args->ray, args->N, i);
    collect->crossings.push_back(
        {t, RTCHitN_geomID(args->hit, args->N, i), ng_dot_dir > 0.f ? 1 : -1});
    args->valid[i] = 0;  // reject: keep looking for further hits
  }
}

// Net number of solids the point `o` is inside, from all crossings of the ray from o along d.
// Two hits of one geometry at the same distance and side (a ray through a shared triangle edge)
// count once.
int solidsContaining(RTCScene scene, CollectContext& collect, const Eigen::Vector3f& o,
                     const Eigen::Vector3f& d) {
  collect.crossings.clear();
  RTCRayHit rh = makeRay(o, d, 0.f, std::numeric_limits<float>::infinity());
  rtcIntersect1(scene, &collect.context, &rh);
  auto& c = collect.crossings;
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) {
    return a.geom_id != b.geom_id ? a.geom_id < b.geom_id : a.t < b.t;
  });
  int winding = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i > 0 && c[i].geom_id == c[i - 1].geom_id && c[i].exit == c[i - 1].exit &&
        std::abs(c[i].t - c[i - 1].t) < 1e-5f) {
      continue;
    }
    winding += c[i].exit;
  }
  return winding;
}

}  // namespace

OccupancyMapBuilder::OccupancyMapBuilder(const OccupancyMapOptions& options) : options_(options) {
  if (!(options_.resolution_m > 0.0) || options_.samples_per_cell < 1) {
    throw std::invalid_argument(
        "OccupancyMapBuilder: resolution_m must be > 0 and samples_per_cell >= 1");
  }
}

OccupancyGrid OccupancyMapBuilder::build(const SceneGeometry& scene) const {
  const OccupancyMapOptions& o = options_;
  SceneGeometry static_only;
  static_only.structure_version = scene.structure_version;
  for (const SceneBody& body : scene.bodies) {
    if (body.kind == BodyKind::kStatic) static_only.bodies.push_back(body);
  }
  EmbreeScene mirror(/*context_filter=*/true);
  mirror.sync(static_only);
  RTCScene rtc_scene = mirror.staticScene();

  Eigen::AlignedBox2d box;
  if (o.bounds) {
    box = *o.bounds;
  } else {
    RTCBounds b;
    rtcGetSceneBounds(rtc_scene, &b);
    if (!(b.upper_x >= b.lower_x))
      throw std::invalid_argument("OccupancyMapBuilder: no static geometry");
    box = Eigen::AlignedBox2d(
        Eigen::Vector2d(b.lower_x, b.lower_y) - Eigen::Vector2d::Constant(o.margin_m),
        Eigen::Vector2d(b.upper_x, b.upper_y) + Eigen::Vector2d::Constant(o.margin_m));
  }
  const double res = o.resolution_m;
  OccupancyGrid grid;
  grid.resolution_m = res;
  // Origin on a multiple of the resolution so that axis-aligned faces on round coordinates fall
  // on cell boundaries.
  grid.origin.x = std::floor(box.min().x() / res) * res;
  grid.origin.y = std::floor(box.min().y() / res) * res;
  grid.origin.yaw = 0.0;
  grid.width = static_cast<int>(std::ceil((box.max().x() - grid.origin.x) / res - 1e-9));
  grid.height = static_cast<int>(std::ceil((box.max().y() - grid.origin.y) / res - 1e-9));
  grid.cells.assign(static_cast<std::size_t>(grid.width) * grid.height, 0);
  const int W = grid.width, H = grid.height, S = o.samples_per_cell;
  const float z = static_cast<float>(o.height_m);
  auto mark = [&](double x, double y) {
    const int ix = static_cast<int>(std::floor((x - grid.origin.x) / res));
    const int iy = static_cast<int>(std::floor((y - grid.origin.y) / res));
    if (ix >= 0 && iy >= 0 && ix < W && iy < H)
      grid.cells[static_cast<std::size_t>(iy) * W + ix] = 100;
  };
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);

  // (1) Inside tests: a point inside closed solids has more exits than entries above it.
  CollectContext collect;
  rtcInitIntersectContext(&collect.context);
  collect.context.filter = &collectFilter;
  for (int iy = 0; iy < H; ++iy) {
    for (int ix = 0; ix < W; ++ix) {
      bool inside = false;
      for (int sy = 0; sy < S && !inside; ++sy) {
        for (int sx = 0; sx < S && !inside; ++sx) {
          const double x = grid.origin.x + (ix + (sx + 0.5) / S) * res;
          const double y = grid.origin.y + (iy + (sy + 0.5) / S) * res;
          inside =
              solidsContaining(rtc_scene, collect,
                               Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), z),
                               Eigen::Vector3f::UnitZ()) > 0;
        }
      }
      if (inside) grid.cells[static_cast<std::size_t>(iy) * W + ix] = 100;
    }
  }
  // (2) Surface crossings along rows (+x) and columns (+y); each hit point is nudged to the solid
  // side of the surface before it marks its cell.
  auto sweep = [&](const Eigen::Vector3f& start, const Eigen::Vector3f& dir, float length) {
    float t = 0.f;
    for (int guard = 0; guard < 100000; ++guard) {
      RTCRayHit rh = makeRay(start, dir, t, length);
      rtcIntersect1(rtc_scene, &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return;
      const float th = rh.ray.tfar;
      const Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
      const float side = n.dot(dir) < 0.f ? 1.f : -1.f;  // +1: entering a solid
      const Eigen::Vector3f p = start + dir * (th + side * 1e-4f);
      mark(p.x(), p.y());
      t = th + 1e-5f;
    }
  };
  const float length_x = static_cast<float>(W * res + 2.0);
  const float length_y = static_cast<float>(H * res + 2.0);
  for (int iy = 0; iy < H * S; ++iy) {
    const double y = grid.origin.y + (iy + 0.5) / S * res;
    sweep(Eigen::Vector3f(static_cast<float>(grid.origin.x - 1.0), static_cast<float>(y), z),
          Eigen::Vector3f::UnitX(), length_x);
  }
  for (int ix = 0; ix < W * S; ++ix) {
    const double x = grid.origin.x + (ix + 0.5) / S * res;
    sweep(Eigen::Vector3f(static_cast<float>(x), static_cast<float>(grid.origin.y - 1.0), z),
          Eigen::Vector3f::UnitY(), length_y);
  }

  // Optional: free cells that the robot cannot reach are unknown.
  if (o.reachable_from) {
    const int sx = static_cast<int>(std::floor((o.reachable_from->x() - grid.origin.x) / res));
    const int sy = static_cast<int>(std::floor((o.reachable_from->y() - grid.origin.y) / res));
    if (sx < 0 || sy < 0 || sx >= W || sy >= H ||
        grid.cells[static_cast<std::size_t>(sy) * W + sx] != 0) {
      throw std::invalid_argument(
          "OccupancyMapBuilder: reachable_from is outside the map or occupied");
    }
    std::vector<std::uint8_t> reached(grid.cells.size(), 0);
    std::deque<std::pair<int, int>> queue{{sx, sy}};
    reached[static_cast<std::size_t>(sy) * W + sx] = 1;
    while (!queue.empty()) {
      const auto [cx, cy] = queue.front();
      queue.pop_front();
      const int nbrs[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (const auto& d : nbrs) {
        const int nx = cx + d[0], ny = cy + d[1];
        if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
        const std::size_t i = static_cast<std::size_t>(ny) * W + nx;
        if (reached[i] || grid.cells[i] != 0) continue;
        reached[i] = 1;
        queue.emplace_back(nx, ny);
      }
    }
    for (std::size_t i = 0; i < grid.cells.size(); ++i) {
      if (grid.cells[i] == 0 && !reached[i]) grid.cells[i] = -1;
    }
  }
  return grid;
}

}  // namespace evb::sim
