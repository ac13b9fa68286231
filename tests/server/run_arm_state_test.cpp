// A live `mini` run publishes what the 3D view poses the robot with: the arm's joints by URDF name
// and the tool's planned path, which the arm follows (the tool lies on it while it moves); and the
// operator's waits as events that open and close.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/mission/run.h"
#include "sim/robot_model.h"
#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

// Distance from p to the polyline through `points`.
double distanceToPolyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector3d a = points[i], ab = points[i + 1] - points[i];
    const double t =
        ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * ab - p).norm());
  }
  if (points.size() == 1) best = (points[0] - p).norm();
  return best;
}

TEST(RunArmState, TheToolMovesAlongThePublishedPlanAndOperatorWaitsClose) {
  RunConfig config;
  config.scenario = "mini";
  config.seed = 1;
  config.realtime_factor = 0.0;
  config.source_root = sourceRoot();
  server::Run run("arm", config);
  // A request opens the desk (a retry opens another while it is open); one event closes it.
  std::mutex mutex;
  bool desk_open = false;
  int closes = 0, closes_of_a_closed_desk = 0;
  run.addEventListener([&](const RunEvent& event) {
    if (event.type != "operator") return;
    const nlohmann::json data = nlohmann::json::parse(event.json);
    std::lock_guard lock(mutex);
    if (data.value("closed", false)) {
      ++closes;
      closes_of_a_closed_desk += desk_open ? 0 : 1;
      desk_open = false;
    } else {
      desk_open = true;
    }
  });
  run.start();

  const sim::RobotModel robot = sim::RobotModel::load(sourceRoot() + "/assets/robot/kmr_iiwa.json");
  const std::string& tool = robot.gripper().tool_frame;
  int moving_snapshots = 0;
  double worst_m = 0.0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(4);
  std::shared_ptr<const RunSnapshot> last;
  while (std::chrono::steady_clock::now() < deadline) {
    std::shared_ptr<const RunSnapshot> snapshot = run.snapshot();
    if (snapshot && snapshot != last) {
      last = snapshot;
      if (snapshot->status != RunStatus::kCreated && snapshot->status != RunStatus::kRunning &&
          snapshot->status != RunStatus::kPaused) {
        break;
      }
      ASSERT_EQ(snapshot->arm_joints.size(), robot.armJoints().size());
      std::vector<double> q;
      for (std::size_t i = 0; i < robot.armJoints().size(); ++i) {
        EXPECT_EQ(snapshot->arm_joints[i].first, robot.armJoints()[i]);
        q.push_back(snapshot->arm_joints[i].second);
      }
      if (snapshot->arm_path_B.size() >= 2) {
        // The arm follows the first trajectory of the plan: its tool is on the path.
        const Eigen::Vector3d p_BE = robot.framePoseInBase(tool, q).translation();
        const double off_m = distanceToPolyline(p_BE, snapshot->arm_path_B);
        worst_m = std::max(worst_m, off_m);
        ++moving_snapshots;
        for (const Eigen::Vector3d& p : snapshot->arm_path_B) {
          EXPECT_LT(p.norm(), 2.5) << "a planned tool point beyond the arm's reach";
          EXPECT_GT(p.z(), 0.0) << "a planned tool point under the floor";
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  run.stop();
  run.wait();
  std::printf("%d snapshots with a planned arm motion; the tool at most %.4f m off its path\n",
              moving_snapshots, worst_m);
  EXPECT_GT(moving_snapshots, 5) << "no snapshot showed a planned arm motion";
  EXPECT_LT(worst_m, 0.02) << "the tool left its published path by " << worst_m << " m";
  std::lock_guard lock(mutex);
  EXPECT_FALSE(desk_open) << "the last operator request never closed";
  EXPECT_EQ(closes_of_a_closed_desk, 0) << "of " << closes << " closes";
}

}  // namespace
}  // namespace evb::server::testing
