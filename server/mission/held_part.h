// What the robot carries on its cup, as the grasp left it: shared by the grasp and place tasks.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "sim/types.h"

namespace evb::mission {

/// The part being carried; empty part_id when nothing is carried on purpose (a part still on
/// the cup after a release is not carried any more).
struct HeldPart {
  std::string part_id;
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  Eigen::Isometry3d X_EO = Eigen::Isometry3d::Identity();  // the part in the cup frame

  bool carrying() const { return !part_id.empty(); }
};

}  // namespace evb::mission
