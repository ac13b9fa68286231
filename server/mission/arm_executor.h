// Executes the arm's activities as a queue of steps: trajectories to follow, vacuum commands,
// waits, and checks or plans made when their turn comes (which may queue more steps or fail).
#pragma once

#include <deque>
#include <functional>
#include <optional>
#include <string>

#include "bt/skills/robot.h"
#include "sim/types.h"

namespace evb::mission {

class RobotIo;

/// One arm activity at a time (look at the table, grasp, place). Nothing blocks: update() is
/// called once per control tick and moves through the steps whose conditions are met.
class ArmExecutor {
 public:
  /// A step that runs when reached; returns a failure reason to end the activity.
  using Call = std::function<std::optional<std::string>()>;

  explicit ArmExecutor(RobotIo& io) : io_(io) {}

  /// Starts a new activity (any queued steps are dropped).
  void begin(const std::string& name);
  /// Ends the activity at once with a failure (a plan made before any step was queued).
  void fail(const std::string& reason);
  void queueTrajectory(sim::JointTrajectory trajectory);
  void queueVacuum(bool on);
  void queueWait(double seconds);
  void queueCall(Call call);

  void update();
  /// Drops the steps and holds the arm where it is.
  void cancel();

  skills::Progress progress() const { return progress_; }
  bool busy() const { return progress_.isRunning(); }
  const std::string& activity() const { return activity_; }
  /// The trajectory the arm follows now (first) and those queued after it, for display.
  std::vector<const sim::JointTrajectory*> plannedTrajectories() const {
    std::vector<const sim::JointTrajectory*> planned;
    for (const Step& step : steps_) {
      if (step.kind == Step::Kind::kTrajectory) planned.push_back(&step.trajectory);
    }
    return planned;
  }

 private:
  struct Step {
    enum class Kind { kTrajectory, kVacuum, kWait, kCall };
    Kind kind = Kind::kWait;
    sim::JointTrajectory trajectory;
    bool vacuum_on = false;
    double wait_s = 0.0;
    Call call;
  };

  RobotIo& io_;
  std::deque<Step> steps_;
  bool step_started_ = false;
  double step_deadline_s_ = 0.0;
  skills::Progress progress_;
  std::string activity_;
};

}  // namespace evb::mission
