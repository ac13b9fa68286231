// The arm's step queue.
#include "server/mission/arm_executor.h"

#include "server/mission/mission_log.h"
#include "server/mission/robot_io.h"

namespace evb::mission {

void ArmExecutor::begin(const std::string& name) {
  steps_.clear();
  step_started_ = false;
  progress_ = skills::Progress::running();
  activity_ = name;
}

void ArmExecutor::fail(const std::string& reason) {
  steps_.clear();
  step_started_ = false;
  progress_ = skills::Progress::failed(reason);
}

void ArmExecutor::queueTrajectory(sim::JointTrajectory trajectory) {
  Step step;
  step.kind = Step::Kind::kTrajectory;
  step.trajectory = std::move(trajectory);
  steps_.push_back(std::move(step));
}

void ArmExecutor::queueVacuum(bool on) {
  Step step;
  step.kind = Step::Kind::kVacuum;
  step.vacuum_on = on;
  steps_.push_back(std::move(step));
}

void ArmExecutor::queueWait(double seconds) {
  Step step;
  step.kind = Step::Kind::kWait;
  step.wait_s = seconds;
  steps_.push_back(std::move(step));
}

void ArmExecutor::queueCall(Call call) {
  Step step;
  step.kind = Step::Kind::kCall;
  step.call = std::move(call);
  steps_.push_back(std::move(step));
}

void ArmExecutor::update() {
  while (progress_.isRunning()) {
    if (steps_.empty()) {
      progress_ = skills::Progress::succeeded();
      return;
    }
    Step& step = steps_.front();
    switch (step.kind) {
      case Step::Kind::kTrajectory:
        if (!step_started_) {
          io_.commandArm(step.trajectory);
          step_started_ = true;
          missionLog()->debug("t={:.2f}s: arm trajectory of {:.2f} s ({} points)", io_.time(),
                              step.trajectory.duration_s(), step.trajectory.times_s.size());
          return;
        }
        if (!io_.armTrajectoryDone()) return;
        break;
      case Step::Kind::kVacuum:
        io_.commandVacuum(step.vacuum_on);
        break;
      case Step::Kind::kWait:
        if (!step_started_) {
          step_started_ = true;
          step_deadline_s_ = io_.time() + step.wait_s;
          return;
        }
        if (io_.time() + 1e-9 < step_deadline_s_) return;
        break;
      case Step::Kind::kCall: {
        // The call may queue steps; take it out of the queue first.
        Call call = std::move(step.call);
        steps_.pop_front();
        step_started_ = false;
        if (std::optional<std::string> failure = call()) {
          steps_.clear();
          progress_ = skills::Progress::failed(*failure);
          return;
        }
        continue;
      }
    }
    steps_.pop_front();
    step_started_ = false;
  }
}

void ArmExecutor::cancel() {
  steps_.clear();
  step_started_ = false;
  progress_ = skills::Progress{};
  io_.holdArm();
}

}  // namespace evb::mission
