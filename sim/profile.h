// Where a trial's wall time goes: scoped steady-clock timers at the seams of a trial (physics,
// sensors, perception, navigation, arm planning, the tree), summed per thread into a TrialProfile.
// Header-only plain code, so that every module may time its own parts without depending on another.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string_view>

namespace evb::sim {

/// The parts of a trial the profile tells apart. Times are exclusive: a section nested inside
/// another (the camera inside a detection, an arm plan inside a tree tick) counts only for itself.
enum class ProfileSection : int {
  kPhysics,            // the World's step (Simbody, contact, vacuum)
  kCamera,             // RGB-D frames (Embree)
  kLasers,             // laser scans (Embree)
  kPerception,         // the robot's own detection work: tray map, re-tracking
  kOperator,           // the simulated person and the desk's tracking of the clicks
  kAmcl,               // localisation
  kCostmap,            // costmap updates from the scans
  kNavPlanning,        // global path (A*) and elastic band
  kNavControl,         // the rest of the navigator's tick: path tracking, checks
  kGraspPlanning,      // grasp plans and reachability checks
  kPlacePlanning,      // place plans
  kArmMotionPlanning,  // free arm motions (to the view pose, back from the bin)
  kArmControl,         // arm executor and held-part watch
  kTree,               // the behaviour tree's own ticking (skills minus what they call)
  kSnapshots,          // snapshots and events for observers
  kStore,              // the results store (evbsort run's main thread, beside the run threads)
  kCount
};

constexpr std::string_view toString(ProfileSection section) {
  constexpr std::array<std::string_view, static_cast<int>(ProfileSection::kCount)> kNames = {
      "physics",     "camera",         "lasers",         "perception",
      "operator",    "amcl",           "costmap",        "nav_planning",
      "nav_control", "grasp_planning", "place_planning", "arm_motion_planning",
      "arm_control", "tree",           "snapshots",      "store"};
  return kNames[static_cast<int>(section)];
}

/// Exclusive seconds and number of timed scopes per section, and the wall time of the whole.
struct TrialProfile {
  std::array<double, static_cast<int>(ProfileSection::kCount)> seconds{};
  std::array<std::uint64_t, static_cast<int>(ProfileSection::kCount)> calls{};
  double total_s = 0.0;  // the recording's wall time; total minus the sections is "other"

  double sectionsSum() const {
    double sum = 0.0;
    for (double s : seconds) sum += s;
    return sum;
  }
  TrialProfile& operator+=(const TrialProfile& other) {
    for (int i = 0; i < static_cast<int>(ProfileSection::kCount); ++i) {
      seconds[i] += other.seconds[i];
      calls[i] += other.calls[i];
    }
    total_s += other.total_s;
    return *this;
  }
};

class ProfileScope;

namespace detail {
struct ProfileThreadState {
  TrialProfile* profile = nullptr;  // null: not recording, every scope is a no-op
  ProfileScope* top = nullptr;      // innermost open scope
};
inline thread_local ProfileThreadState profile_thread_state;
}  // namespace detail

/// Times the enclosing scope into the thread's recording, if one is open; otherwise costs one
/// thread-local read and a branch. Scopes nest; each section gets its time minus its children's.
class ProfileScope {
 public:
  explicit ProfileScope(ProfileSection section) : section_(section) {
    detail::ProfileThreadState& state = detail::profile_thread_state;
    if (state.profile == nullptr) return;
    profile_ = state.profile;
    parent_ = state.top;
    state.top = this;
    start_ = Clock::now();
  }
  ~ProfileScope() {
    if (profile_ == nullptr) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const int i = static_cast<int>(section_);
    profile_->seconds[i] += elapsed - children_s_;
    ++profile_->calls[i];
    if (parent_ != nullptr) parent_->children_s_ += elapsed;
    detail::profile_thread_state.top = parent_;
  }
  ProfileScope(const ProfileScope&) = delete;
  ProfileScope& operator=(const ProfileScope&) = delete;

 private:
  using Clock = std::chrono::steady_clock;
  ProfileSection section_;
  TrialProfile* profile_ = nullptr;
  ProfileScope* parent_ = nullptr;
  Clock::time_point start_{};
  double children_s_ = 0.0;
};

/// Records the scopes this thread runs into `profile` while it lives (null: records nothing),
/// and its own wall time into profile->total_s. One recording per thread at a time.
class ProfileRecording {
 public:
  explicit ProfileRecording(TrialProfile* profile) : profile_(profile) {
    if (profile_ == nullptr) return;
    detail::profile_thread_state = {profile_, nullptr};
    start_ = std::chrono::steady_clock::now();
  }
  ~ProfileRecording() {
    if (profile_ == nullptr) return;
    profile_->total_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    detail::profile_thread_state = {};
  }
  ProfileRecording(const ProfileRecording&) = delete;
  ProfileRecording& operator=(const ProfileRecording&) = delete;

 private:
  TrialProfile* profile_;
  std::chrono::steady_clock::time_point start_{};
};

}  // namespace evb::sim
