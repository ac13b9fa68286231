// Sensors benchmark: full RGB-D frames per second on both cores (shaded with shadows, as the
// scenario lights it, and flat, side by side), laser sweeps per second, our camera's ray rate
// against a bare rtcIntersect16 loop over the same rays (Embree's own figure).
// EVB_BENCH_IMAGES=DIR also writes what the camera sees from every view point of case A (arm in
// LookAtTable), shaded and flat, as PNGs into DIR (<view point>_shaded.png, <view point>_flat.png).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <string>
#include <thread>

#include "sim/image_io.h"
#include "sim/scenario.h"
#include "sim/sensors.h"
#include "sim/world.h"
#include "tests/bench/suites.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::bench {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Calls per wall-clock second and per CPU second of this process (all its threads): the second
// stays meaningful when other jobs share the cores.
struct Rate {
  double per_s = 0.0;
  double per_cpu_s = 0.0;
};

// Runs `body` repeatedly for at least min_s seconds (and min_reps times).
template <typename F>
Rate rate(double min_s, int min_reps, F&& body) {
  for (int i = 0; i < 3; ++i) body(i);  // warm-up
  const Clock::time_point start = Clock::now();
  const double cpu_start = processCpuSeconds();
  int reps = 0;
  while (reps < min_reps || secondsSince(start) < min_s) body(reps++);
  return {reps / secondsSince(start), reps / (processCpuSeconds() - cpu_start)};
}

Rate best(const Rate& a, const Rate& b) {
  return {std::max(a.per_s, b.per_s), std::max(a.per_cpu_s, b.per_cpu_s)};
}

double loadAverage() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

}  // namespace

void runSensorsBench(const Options& options, std::vector<Figure>& figures) {
  const double min_s = options.quick ? 0.3 : 2.0;
  // The case A scene seen from the LookAtTable view (base at the bottom view point, arm in the
  // LookAtTable configuration), as the skills see it.
  std::unique_ptr<sim::World> world = sim::World::load("case_a", options.source_root, 1);
  const sim::Scenario& scenario = world->scenario();
  const sim::Pose2 view = scenario.view_points.begin()->second.pose;
  world->setBasePose(view);
  world->setArmPositions(scenario.look_at_table_rad);
  const Eigen::Isometry3d X_WC = world->framePose("camera_optical_frame");
  const Eigen::Isometry3d X_WB = sim::testing::planarPose(view.x, view.y, 0.0, view.yaw);
  sim::SceneGeometry scene = world->sceneGeometry();
  sim::SensorsOptions sensor_options =
      sim::SensorsOptions::fromSpecs(world->robot().camera(), world->robot().lasers(), 1);
  sensor_options.camera.lighting = scenario.lighting;
  sim::Sensors sensors(sensor_options);
  sensors.sync(scene);
  // The same camera with the other shadings, rendering the same mirror.
  sim::RgbdCameraOptions flat_options = sensors.camera().options();
  flat_options.lighting.shading = sim::Shading::kFlat;
  sim::RgbdCamera flat_camera(flat_options);
  sim::RgbdCameraOptions no_shadow_options = sensors.camera().options();
  for (sim::Light& light : no_shadow_options.lighting.lights) light.shadows = false;
  sim::RgbdCamera no_shadow_camera(no_shadow_options);
  sim::RgbdFrame frame;
  const double pixels = 640.0 * 480.0;
  // A part and the arm link move every frame, so each frame pays for a sync as in a run.
  std::size_t moving = 0;
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    if (scene.bodies[i].kind == sim::BodyKind::kPart) moving = i;
  }
  const auto frames = [&](sim::RgbdCamera& camera) {
    return [&, cam = &camera](int i) {
      scene.bodies[moving].X_WB.translation().z() = 0.55 + 0.001 * (i % 10);
      scene.bodies[moving].pose_version++;
      scene.time_s += 1.0 / 15;
      sensors.sync(scene);
      cam->render(sensors.embreeScene(), X_WC, scene.time_s, frame);
    };
  };
  // Shaded and flat alternate, twice each, and the better run of each counts: a job starting on
  // the other core then slows one run of each, not one mode.
  Rate camera_fps, camera_fps_flat, camera_fps_no_shadows;
  for (int round = 0; round < 2; ++round) {
    camera_fps = best(camera_fps, rate(min_s, 20, frames(sensors.camera())));
    camera_fps_flat = best(camera_fps_flat, rate(min_s, 20, frames(flat_camera)));
    camera_fps_no_shadows = best(camera_fps_no_shadows, rate(min_s, 20, frames(no_shadow_camera)));
  }
  if (const char* dir = std::getenv("EVB_BENCH_IMAGES"); dir != nullptr && *dir != '\0') {
    // Every view point with the arm in LookAtTable, as the robot sees the tray, then back.
    for (const auto& [id, view_point] : scenario.view_points) {
      world->setBasePose(view_point.pose);
      const Eigen::Isometry3d X_WC_view = world->framePose("camera_optical_frame");
      sensors.sync(world->sceneGeometry());
      sensors.camera().render(sensors.embreeScene(), X_WC_view, 0.0, frame);
      sim::writeBytes(std::string(dir) + "/" + id + "_shaded.png", sim::encodeRgbPng(frame));
      flat_camera.render(sensors.embreeScene(), X_WC_view, 0.0, frame);
      sim::writeBytes(std::string(dir) + "/" + id + "_flat.png", sim::encodeRgbPng(frame));
    }
    world->setBasePose(view);
    sensors.sync(scene);
  }
  sensors.renderRgbd(X_WC, scene.time_s, frame);
  std::size_t valid = 0;
  for (float z : frame.depth_m) valid += z > 0.f;
  const Rate bare_fps =
      rate(min_s, 20, [&](int) { sensors.camera().traceBare(sensors.embreeScene(), X_WC); });

  sim::RgbdCameraOptions one_core = sensors.camera().options();
  one_core.threads = 1;
  sim::RgbdCamera camera_1(one_core);
  one_core.lighting.shading = sim::Shading::kFlat;
  sim::RgbdCamera flat_camera_1(one_core);
  Rate camera_fps_1, camera_fps_1_flat;
  for (int round = 0; round < 2; ++round) {
    camera_fps_1 = best(camera_fps_1, rate(min_s, 10, [&](int i) {
                          camera_1.render(sensors.embreeScene(), X_WC, i, frame);
                        }));
    camera_fps_1_flat = best(camera_fps_1_flat, rate(min_s, 10, [&](int i) {
                               flat_camera_1.render(sensors.embreeScene(), X_WC, i, frame);
                             }));
  }
  const Rate bare_fps_1 =
      rate(min_s, 10, [&](int) { camera_1.traceBare(sensors.embreeScene(), X_WC); });

  // Lasers: one sweep of 541 beams on one core, the base at the view point.
  sim::LaserScan scan;
  const Rate scans_per_s = rate(min_s, 200, [&](int i) {
    sensors.scanLaser(static_cast<std::size_t>(i % 2), X_WB, i * 0.08, scan);
  });

  figures.push_back({"camera_fps", camera_fps.per_s, "frames/s", ">= 100 (shaded, shadows)"});
  figures.push_back({"camera_fps_flat", camera_fps_flat.per_s, "frames/s", ""});
  figures.push_back({"camera_fps_shaded_no_shadows", camera_fps_no_shadows.per_s, "frames/s", ""});
  figures.push_back({"camera_fps_1core", camera_fps_1.per_s, "frames/s", ""});
  figures.push_back({"camera_fps_1core_flat", camera_fps_1_flat.per_s, "frames/s", ""});
  figures.push_back({"camera_shaded_vs_flat_cpu_ratio",
                     camera_fps_1.per_cpu_s / camera_fps_1_flat.per_cpu_s, "", ""});
  figures.push_back({"camera_frames_per_cpu_s", camera_fps.per_cpu_s, "frames/cpu-s", ""});
  figures.push_back({"embree_mrays_per_s", camera_fps.per_s * pixels / 1e6, "Mrays/s", ""});
  figures.push_back({"embree_bare_mrays_per_s", bare_fps.per_s * pixels / 1e6, "Mrays/s", ""});
  figures.push_back({"embree_bare_mrays_per_s_1core", bare_fps_1.per_s * pixels / 1e6, "Mrays/s",
                     "~60 (simpler scene)"});
  figures.push_back(
      {"embree_bare_mrays_per_cpu_s", bare_fps_1.per_cpu_s * pixels / 1e6, "Mrays/cpu-s", ""});
  figures.push_back({"camera_vs_bare_embree_ratio", camera_fps.per_s / bare_fps.per_s, "", ""});
  figures.push_back(
      {"camera_vs_bare_embree_ratio_cpu", camera_fps_1.per_cpu_s / bare_fps_1.per_cpu_s, "", ""});
  figures.push_back({"camera_valid_depth_fraction", static_cast<double>(valid) / pixels, "", ""});
  figures.push_back({"laser_scans_per_s", scans_per_s.per_s, "scans/s", ">= 5000"});
  figures.push_back({"laser_scans_per_cpu_s", scans_per_s.per_cpu_s, "scans/cpu-s", ""});
  figures.push_back({"laser_mrays_per_s", scans_per_s.per_s * 541 / 1e6, "Mrays/s", ""});
  figures.push_back(
      {"host_load_average_1min", loadAverage(), "", "figures are shared-core if > 2"});
  figures.push_back({"sensors_scene_bodies", static_cast<double>(scene.bodies.size()), "", ""});
}

}  // namespace evb::bench
