// The simulated person: what it sees, which part it picks, how it clicks.
#include "server/mission/simulated_operator_agent.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "perception/object_model.h"
#include "perception/tracker.h"
#include "server/mission/operator_desk.h"
#include "server/mission/part_ledger.h"
#include "server/mission/sim_robot_io.h"
#include "sim/scoring.h"
#include "sim/world.h"

namespace evb::mission {
namespace {

perception::OperatorConfig operatorConfig(const SimulatedOperatorOptions& options) {
  perception::OperatorConfig config;
  config.pixel_sigma = options.pixel_sigma_px;
  config.reaction_time_s = options.reaction_time_s;
  config.fault_probability = options.fault_probability;
  return config;
}

}  // namespace

// A part of the class a person at the screen could click: on the tray, not given up, well
// visible in the request's frame.
struct SimulatedOperatorAgent::Visible {
  sim::PartState state;
  Eigen::Isometry3d X_CO;
  int pixels = 0;
};

SimulatedOperatorAgent::SimulatedOperatorAgent(sim::World& world, const SimRobotIo& io,
                                               OperatorDesk& desk,
                                               const perception::Tracker& tracker,
                                               const PartLedger& ledger, std::uint64_t seed,
                                               SimulatedOperatorOptions options)
    : world_(world),
      io_(io),
      desk_(desk),
      tracker_(tracker),
      ledger_(ledger),
      options_(options),
      person_(seed, operatorConfig(options)) {}

void SimulatedOperatorAgent::update() {
  if (!options_.answers_requests || !desk_.isOpen() || desk_.awaitingAcceptance()) return;
  if (world_.time() + 1e-9 < desk_.requestOpenTimeS() + options_.reaction_time_s) return;
  answerNow();
}

std::vector<SimulatedOperatorAgent::Visible> SimulatedOperatorAgent::visibleParts(
    const sim::PartClass* only_class) const {
  const sim::RgbdFrame& frame = *desk_.frame();
  std::map<std::string, int> pixel_count;
  std::map<int, std::string> names;
  for (const sim::SceneBody& body : world_.sceneGeometry().bodies) {
    if (body.kind == sim::BodyKind::kPart) names[body.id] = body.name;
  }
  for (std::int32_t id : io_.lastFrameLabels()) {
    if (id < 0) continue;
    auto it = names.find(id);
    if (it != names.end()) ++pixel_count[it->second];
  }
  const std::vector<sim::PartScore> scores =
      sim::scoreParts(world_.scenario(), world_.catalog(), world_.partStates());
  std::set<std::string> on_tray;
  for (const sim::PartScore& score : scores) {
    if (score.location == sim::PartLocation::kInTray) on_tray.insert(score.id);
  }
  const Eigen::Isometry3d X_CW = frame.X_WC_true.inverse();
  std::vector<Visible> visible;
  for (const sim::PartState& part : world_.partStates()) {
    if (only_class != nullptr && part.part_class != *only_class) continue;
    if (!on_tray.count(part.id)) continue;
    if (ledger_.givenUp(part.id)) continue;
    const int pixels = pixel_count.count(part.id) ? pixel_count.at(part.id) : 0;
    const Eigen::Isometry3d X_CO = X_CW * part.X_WO;
    // Every init point must be in view for the operator to click it.
    const perception::ObjectModel& model = tracker_.model(part.part_class);
    bool in_view = pixels >= 300;
    for (const perception::InitPoint& point : model.init_points) {
      const Eigen::Vector3d p_C = X_CO * point.p_O;
      if (p_C.z() <= 0.05) {
        in_view = false;
        break;
      }
      const sim::ImagePoint uv = perception::project(frame.intrinsics, p_C);
      if (uv.u < 4 || uv.v < 4 || uv.u > frame.intrinsics.width - 4 ||
          uv.v > frame.intrinsics.height - 4) {
        in_view = false;
        break;
      }
    }
    if (in_view) visible.push_back({part, X_CO, pixels});
  }
  return visible;
}

void SimulatedOperatorAgent::answerNow() {
  if (desk_.awaitingAcceptance()) {
    desk_.accept();
    return;
  }
  if (!desk_.isOpen()) throw OperatorStateError("no operator request is pending");
  const sim::PartClass part_class = desk_.request()->part_class;
  std::vector<Visible> candidates = visibleParts(&part_class);
  if (candidates.empty()) {
    desk_.decline();
    return;
  }
  // A person picks the part nearest to the robot (the shortest trip).
  const sim::Pose2 base = world_.trueBasePose();
  std::sort(candidates.begin(), candidates.end(), [&](const Visible& a, const Visible& b) {
    const auto da = std::hypot(a.state.X_WO.translation().x() - base.x,
                               a.state.X_WO.translation().y() - base.y);
    const auto db = std::hypot(b.state.X_WO.translation().x() - base.x,
                               b.state.X_WO.translation().y() - base.y);
    return da != db ? da < db : a.state.id < b.state.id;
  });
  const Visible& chosen = candidates.front();
  std::vector<perception::DecoyPart> decoys;
  for (const Visible& other : visibleParts(nullptr)) {
    if (other.state.id == chosen.state.id) continue;
    decoys.push_back({&tracker_.model(other.state.part_class), other.X_CO});
  }
  const perception::OperatorAnswer answer =
      person_.click(tracker_.model(part_class), chosen.X_CO, desk_.frame()->intrinsics, decoys);
  const TrackingOutcome outcome = desk_.answer(answer.points);
  if (answer.fault != perception::OperatorFault::kNone) {
    ++faults_;
    if (outcome.accepted) ++faults_accepted_;
  }
  if (outcome.accepted) desk_.accept();
}

}  // namespace evb::mission
