// The place: its plan over the release grid, and the release that follows it.
#include "server/mission/place_task.h"

#include <algorithm>
#include <optional>

#include "planning/part_geometry.h"
#include "server/mission/arm_executor.h"
#include "server/mission/arm_planners.h"
#include "server/mission/held_part.h"
#include "server/mission/mission_log.h"
#include "server/mission/navigation_driver.h"
#include "server/mission/part_ledger.h"
#include "server/mission/robot_io.h"
#include "sim/profile.h"

namespace evb::mission {

std::vector<Eigen::Vector2d> releaseSpots(const sim::BinSpec& bin,
                                          const planning::PartGeometry& part, int already_placed) {
  Eigen::Vector2d half_part = Eigen::Vector2d::Zero();
  for (const sim::Shape& shape : part.shapes_O) {
    const Eigen::Vector2d c = shape.X_BS.translation().head<2>();
    const Eigen::Vector2d h = shape.half_extents_m.head<2>();
    half_part = half_part.cwiseMax((c.cwiseAbs() + h));
  }
  const double gap = 0.03;
  const Eigen::Vector2d inner(bin.size_m.x() - 2.0 * bin.wall_thickness_m - 2.0 * gap,
                              bin.size_m.y() - 2.0 * bin.wall_thickness_m - 2.0 * gap);
  const int cols = std::max(1, static_cast<int>(inner.x() / (2.0 * half_part.x() + gap)));
  const int rows = std::max(1, static_cast<int>(inner.y() / (2.0 * half_part.y() + gap)));
  const Eigen::Vector2d pitch(inner.x() / cols, inner.y() / rows);
  std::vector<Eigen::Vector2d> cells;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      cells.emplace_back(-0.5 * inner.x() + (c + 0.5) * pitch.x(),
                         -0.5 * inner.y() + (r + 0.5) * pitch.y());
  std::vector<Eigen::Vector2d> spots;
  const int n = static_cast<int>(cells.size());
  for (int k = 0; k < std::min(n, 6); ++k) spots.push_back(cells[(already_placed + k) % n]);
  return spots;
}

PlaceTask::PlaceTask(const sim::Scenario& scenario, RobotIo& io, ArmExecutor& arm,
                     ArmPlanners& planners, const NavigationDriver& nav, PartLedger& ledger,
                     HeldPart& held)
    : scenario_(scenario),
      io_(io),
      arm_(arm),
      planners_(planners),
      nav_(nav),
      ledger_(ledger),
      held_(held) {}

void PlaceTask::start(const std::string& bin_id) {
  arm_.begin("place");
  const sim::BinSpec* bin = scenario_.bin(bin_id);
  if (bin == nullptr) {
    arm_.fail("place: unknown bin \"" + bin_id + "\"");
    return;
  }
  if (!io_.vacuumHolding() || !held_.carrying()) {
    arm_.fail("place: not_holding (the part was dropped)");
    return;
  }
  std::optional<sim::ProfileScope> timed(sim::ProfileSection::kPlacePlanning);
  planners_.prepareScene(nav_.estimate());
  planning::PlaceRequest request;
  request.X_W_bin = planning::toIsometry(bin->pose);
  request.bin_size_m = bin->size_m;
  request.part = planners_.partGeometry(held_.part_class);
  request.X_EO = held_.X_EO;
  request.part_body_id = planners_.bodyIdOf(held_.part_id);
  request.q_start = io_.armJointPositions();
  request.release_spots_m = releaseSpots(*bin, request.part, placed_per_bin_[bin->id]);
  planners_.collision().detachPart();  // the place planner attaches it for its call
  const planning::PlacePlan plan = planners_.place().plan(request);
  planners_.collision().attachPart(request.part.shapes_O, held_.X_EO, request.part_body_id);
  timed.reset();
  if (!plan.ok()) {
    arm_.fail(ArmPlanners::failureMessage("place", plan.failure, plan.message));
    return;
  }
  for (const planning::ArmSegment& segment : plan.segments) {
    if (segment.name != "retreat") arm_.queueTrajectory(segment.trajectory);
  }
  const std::string part_id = held_.part_id;
  // Releasing on purpose: the vacuum watch must not take it for a drop.
  arm_.queueCall([this]() -> std::optional<std::string> {
    held_.part_id.clear();
    return std::nullopt;
  });
  arm_.queueVacuum(false);
  arm_.queueWait(0.8);
  for (const planning::ArmSegment& segment : plan.segments) {
    if (segment.name == "retreat") arm_.queueTrajectory(segment.trajectory);
  }
  arm_.queueCall([this, part_id, placed_key = bin->id]() -> std::optional<std::string> {
    if (io_.vacuumHolding()) {
      return std::string("place: release_failed (the part stayed on the cup)");
    }
    planners_.collision().detachPart();
    ledger_.log(part_id).release_time_s = io_.time();
    ++placed_per_bin_[placed_key];
    missionLog()->debug("t={:.1f}s: released {}", io_.time(), part_id);
    const sim::ArmConfig view = sim::toArmConfig(scenario_.look_at_table_rad);
    std::string failure;
    planning::ArmFailure kind = planning::ArmFailure::kNone;
    std::optional<sim::JointTrajectory> back = planners_.planTo(
        view, nav_.estimate(), "place: back to the view pose", &failure, {}, &kind);
    if (!back && kind == planning::ArmFailure::kStartInCollision) {
      // The part just let go may lie against the cup or the camera (a low release): leaving it
      // means moving away from it, so it is no obstacle for this motion. Left hanging in the
      // bin, the arm would be driven to the next view point and into the tray.
      missionLog()->debug("t={:.1f}s: {} lies against the arm ({}); leaving it regardless",
                          io_.time(), part_id, failure);
      back = planners_.planTo(view, nav_.estimate(), "place: back to the view pose", &failure,
                              {planners_.bodyIdOf(part_id)});
    }
    if (back) {
      arm_.queueTrajectory(*back);
    } else {
      missionLog()->info("t={:.1f}s: {}; the arm stays above the bin", io_.time(), failure);
    }
    return std::nullopt;
  });
}

}  // namespace evb::mission
