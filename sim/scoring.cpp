// Judges where each part ended up from its ground-truth pose.
#include "sim/scoring.h"

#include "sim/detail/geometry2d.h"

namespace evb::sim {

const char* toString(PartLocation location) {
  switch (location) {
    case PartLocation::kInOwnBin:
      return "in_own_bin";
    case PartLocation::kInWrongBin:
      return "in_wrong_bin";
    case PartLocation::kOnFloor:
      return "on_floor";
    case PartLocation::kInTray:
      return "in_tray";
    case PartLocation::kHeld:
      return "held";
    case PartLocation::kElsewhere:
      return "elsewhere";
  }
  return "elsewhere";
}

std::vector<PartScore> scoreParts(const Scenario& scenario, const PartCatalog& catalog,
                                  const std::vector<PartState>& parts) {
  std::vector<PartScore> out;
  const TraySpec& tray = scenario.tray;
  detail::Rect2 tray_inner{tray.center_m, tray.innerHalfSize(), 0.0};
  for (const PartState& p : parts) {
    PartScore s;
    s.id = p.id;
    s.part_class = p.part_class;
    Eigen::Vector3d com = p.X_WO * catalog.at(p.part_class).com_O_m;
    if (p.held) {
      s.location = PartLocation::kHeld;
    } else {
      for (const BinSpec& bin : scenario.bins) {
        if (bin.containsPoint(com)) {
          s.bin_id = bin.id;
          s.location =
              bin.part_class == p.part_class ? PartLocation::kInOwnBin : PartLocation::kInWrongBin;
        }
      }
      if (s.bin_id.empty()) {
        if (com.z() < 0.2) {
          s.location = PartLocation::kOnFloor;
        } else if (tray_inner.contains(com.head<2>()) && com.z() > tray.floor_top_z_m - 0.01 &&
                   com.z() < tray.floor_top_z_m + 0.3) {
          s.location = PartLocation::kInTray;
        } else {
          s.location = PartLocation::kElsewhere;
        }
      }
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace evb::sim
