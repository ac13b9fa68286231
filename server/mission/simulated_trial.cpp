// Wiring of a simulated trial.
#include "server/mission/simulated_trial.h"

#include "perception/object_model.h"
#include "planning/cell_poses.h"
#include "planning/occupancy_map.h"
#include "sim/occupancy_map_builder.h"
#include "sim/profile.h"
#include "sim/sensors.h"
#include "sim/world.h"

namespace evb::mission {
namespace {

constexpr double kLocalisationMapResolution_m = 0.01;

// The map the robot navigates on: the static scene at laser height, as a survey would give, in
// cells of `resolution_m`.
std::shared_ptr<const planning::OccupancyMap> surveyMap(sim::World& world,
                                                        double resolution_m = 0.05) {
  sim::OccupancyMapOptions map_options;
  map_options.resolution_m = resolution_m;
  const sim::Pose2 start = world.scenario().start_pose;
  map_options.reachable_from = Eigen::Vector2d(start.x, start.y);
  const sim::OccupancyGrid grid =
      sim::OccupancyMapBuilder(map_options).build(world.sceneGeometry());
  return std::make_shared<const planning::OccupancyMap>(grid);
}

// Which part the operator chose, for the report only: the true part of the class nearest to the
// estimate (the robot itself acts on the estimate).
PartLedger::Identifier partIdentifier(const sim::World& world) {
  return [&world](sim::PartClass part_class, const Eigen::Isometry3d& X_WO) {
    std::string best;
    double best_distance = 0.15;
    for (const sim::PartState& part : world.partStates()) {
      if (part.part_class != part_class) continue;
      const double d = (part.X_WO.translation() - X_WO.translation()).norm();
      if (d < best_distance) {
        best_distance = d;
        best = part.id;
      }
    }
    return best;
  };
}

// The world of the scenario, with the view points and base poses the file leaves out computed
// from the workstation: the World holds the scenario the robot knows.
std::unique_ptr<sim::World> loadWorld(const std::string& scenario, const std::string& source_root,
                                      std::uint64_t seed) {
  sim::Scenario s = sim::loadScenario(sim::scenarioPath(scenario, source_root),
                                      source_root.empty() ? "" : source_root + "/assets");
  const sim::RobotModel robot = sim::RobotModel::load(s.robot_file);
  planning::completeCellPoses(s, robot);
  const sim::PartCatalog catalog = sim::PartCatalog::load(s.catalog_file);
  return std::make_unique<sim::World>(s, robot, catalog, seed);
}

}  // namespace

SimulatedTrial::SimulatedTrial(const SimulatedTrialOptions& options)
    : seeds_(options.seed),
      world_(loadWorld(options.scenario, options.source_root, seeds_.seed(SeedStream::kWorld))) {
  sim::SensorsOptions sensor_options = sim::SensorsOptions::kmrIiwaDefaults();
  sensor_options.seed = seeds_.seed(SeedStream::kSensors);
  sensor_options.camera.lighting = world_->scenario().lighting;
  sensor_options.camera.threads = options.render_threads;
  sensors_ = std::make_unique<sim::Sensors>(sensor_options);
  io_ = std::make_unique<SimRobotIo>(*world_, *sensors_);
  ledger_ = PartLedger(partIdentifier(*world_));
  KmrRobotOptions robot_options = options.robot;
  if (robot_options.models_dir.empty()) {
    robot_options.models_dir = perception::defaultModelsDir(options.source_root);
  }
  // Localisation gets a 1 cm survey: in 5 cm cells a table edge sized to the cm (a user's or a
  // generated layout) is up to 5 cm off, and AMCL's estimate beside it was 2 cm off. At 1 cm,
  // faces on 5 cm multiples (the shipped layouts') still fall on cell boundaries, and the field
  // costs the same per beam.
  const CellKnowledge cell{world_->scenario(), world_->robot(), surveyMap(*world_),
                           surveyMap(*world_, kLocalisationMapResolution_m)};
  robot_ = std::make_unique<KmrRobot>(*io_, cell, seeds_, ledger_, robot_options);
  person_ = std::make_unique<SimulatedOperatorAgent>(
      *world_, *io_, robot_->desk(), robot_->tracker(), ledger_,
      seeds_.seed(SeedStream::kSimulatedOperator), options.person);
  environment_ = std::make_unique<Environment>(*world_, seeds_.seed(SeedStream::kObstacles));
  robot_->navigation().setDrivePlannedListener(
      [env = environment_.get()](const sim::Pose2& goal, const sim::Pose2& from,
                                 const planning::Path2& path) {
        env->onDrivePlanned(goal, from, path);
      });
}

SimulatedTrial::~SimulatedTrial() = default;

void SimulatedTrial::step(double dt_s) {
  {
    const sim::ProfileScope timed(sim::ProfileSection::kPhysics);
    world_->step(dt_s);
  }
  robot_->update();
  const sim::ProfileScope timed(sim::ProfileSection::kOperator);
  person_->update();
}

void SimulatedTrial::run(double seconds) {
  for (double t = 0.0; t < seconds - 1e-9; t += 0.01) step(0.01);
}

void SimulatedTrial::teleportBase(const sim::Pose2& pose) {
  robot_->cancelNavigation();
  world_->setBasePose(pose);
  robot_->relocalise(pose, 0.01, 0.005);
}

}  // namespace evb::mission
