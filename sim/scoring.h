// Where each part ended up (in its bin, a wrong bin, on the floor, still in the tray, held).
#pragma once

#include <string>
#include <vector>

#include "sim/scenario.h"
#include "sim/world.h"

namespace evb::sim {

/// The final location of one part, judged from its ground-truth pose.
enum class PartLocation { kInOwnBin, kInWrongBin, kOnFloor, kInTray, kHeld, kElsewhere };

/// "in_own_bin", "in_wrong_bin", "on_floor", "in_tray", "held", "elsewhere".
const char* toString(PartLocation location);

struct PartScore {
  std::string id;
  PartClass part_class = PartClass::kCoverPlateA;
  PartLocation location = PartLocation::kElsewhere;
  std::string bin_id;  // the bin it is in, if any
};

/// Judges every part: a part is in a bin when its centre of mass lies inside the bin's inner
/// volume; on the floor when its COM is below 0.2 m and outside every bin; in the tray when its COM
/// is above the tray's inner floor. Held parts count as held whatever their position.
std::vector<PartScore> scoreParts(const Scenario& scenario, const PartCatalog& catalog,
                                  const std::vector<PartState>& parts);

}  // namespace evb::sim
