// Sim benchmark: real-time factor of case A with the robot driving and the arm moving (sensors
// off), the cost of one 10 ms control step, and the real-time factor while a part falls into a bin.
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>
#include <string>

#include "sim/world.h"
#include "tests/bench/suites.h"

namespace evb::bench {
namespace {

using Clock = std::chrono::steady_clock;

double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Drives the base back and forth and swings the arm between home and LookAtTable, as a mission
// does between grasps; returns sim seconds per CPU second.
double idleRtf(sim::World& w, double sim_s, double* step_us) {
  const std::vector<double> home = w.robot().armHome();
  const std::vector<double> look = w.scenario().look_at_table_rad;
  const double dt = 0.01;
  const int steps = static_cast<int>(sim_s / dt);
  const double cpu0 = cpuSeconds();
  for (int i = 0; i < steps; ++i) {
    if (i % 400 == 0) {  // every 4 s: a new base command and a new arm motion
      // Back and forth along the free strip by the start pose (x = -3.6), away from the parts.
      int phase = (i / 400) % 2;
      w.setBaseVelocity({0.0, phase == 0 ? 0.6 : -0.6, phase == 0 ? 0.05 : -0.05});
      sim::JointTrajectory tr;
      tr.times_s = {3.0};
      tr.positions_rad = {sim::toArmConfig(phase == 0 ? look : home)};
      w.setArmTrajectory(tr);
    }
    w.step(dt);
  }
  const double cpu = cpuSeconds() - cpu0;
  if (step_us) *step_us = 1e6 * cpu / steps;
  return sim_s / cpu;
}

}  // namespace

void runSimBench(const Options& options, std::vector<Figure>& figures) {
  const double sim_s = options.quick ? 20.0 : 120.0;
  auto w = sim::World::load("case_a", options.source_root, 1);
  double step_us = 0.0;
  double rtf = idleRtf(*w, sim_s, &step_us);
  figures.push_back({"sim_rtf_case_a_idle", rtf, "x real time", ">= 50"});
  figures.push_back({"sim_step_us", step_us, "us per 10 ms step", ""});

  // A part released above its bin: the integrator runs (contact, micro-steps) until it sleeps.
  auto d = sim::World::load("case_a", options.source_root, 1);
  const sim::BinSpec* bin = d->scenario().binFor(sim::PartClass::kBatteryModule);
  const int drops = options.quick ? 2 : 6;
  const double cpu0 = cpuSeconds();
  for (int k = 0; k < drops; ++k) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(bin->pose.x + 0.02 * k, bin->pose.y, bin->size_m.z() + 0.15);
    d->setPartPose("battery_module_" + std::to_string(k + 1), X);
    for (int i = 0; i < 200; ++i) d->step(0.01);
  }
  const double drop_rtf = drops * 2.0 / (cpuSeconds() - cpu0);
  figures.push_back({"sim_rtf_part_drop", drop_rtf, "x real time", ""});
  figures.push_back(
      {"sim_awake_parts_after_drops", static_cast<double>(d->awakePartCount()), "parts", "0"});
}

}  // namespace evb::bench
