// Shared helpers of the world tests: load the shipped scenarios once per process.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "sim/part_catalog.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace evb::sim::testing {

inline std::string sourceRoot() { return EVB_SOURCE_ROOT; }

struct Assets {
  Scenario scenario;
  RobotModel robot;
  PartCatalog catalog;
};

inline const Assets& assets(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Assets>> cache;
  auto& slot = cache[name];
  if (!slot) {
    Scenario s = loadScenario(scenarioPath(name, sourceRoot()));
    RobotModel r = RobotModel::load(s.robot_file);
    PartCatalog c = PartCatalog::load(s.catalog_file);
    slot = std::make_unique<Assets>(Assets{std::move(s), std::move(r), std::move(c)});
  }
  return *slot;
}

inline std::unique_ptr<World> makeWorld(const std::string& name, std::uint64_t seed = 1) {
  const Assets& a = assets(name);
  return std::make_unique<World>(a.scenario, a.robot, a.catalog, seed);
}

inline Eigen::Isometry3d poseAt(double x, double y, double z, double yaw = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

}  // namespace evb::sim::testing
