// Placing the carried part (the paper's Place action): a level release low inside the class's
// bin, on a grid of spots so parts do not land on each other; vacuum off, the release checked,
// and the arm back to the viewing configuration for the drive.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "sim/scenario.h"

namespace evb::planning {
struct PartGeometry;
}

namespace evb::mission {

class RobotIo;
class ArmExecutor;
class ArmPlanners;
class NavigationDriver;
class PartLedger;
struct HeldPart;

/// Spots on a grid over the bin floor (bin frame, m), one cell per part with room around it,
/// starting at the cell after the last part released there; at most six, in the order to try.
std::vector<Eigen::Vector2d> releaseSpots(const sim::BinSpec& bin,
                                          const planning::PartGeometry& part, int already_placed);

class PlaceTask {
 public:
  PlaceTask(const sim::Scenario& scenario, RobotIo& io, ArmExecutor& arm, ArmPlanners& planners,
            const NavigationDriver& nav, PartLedger& ledger, HeldPart& held);

  void start(const std::string& bin_id);

 private:
  const sim::Scenario& scenario_;
  RobotIo& io_;
  ArmExecutor& arm_;
  ArmPlanners& planners_;
  const NavigationDriver& nav_;
  PartLedger& ledger_;
  HeldPart& held_;
  std::map<std::string, int> placed_per_bin_;  // releases so far, to spread the parts
};

}  // namespace evb::mission
