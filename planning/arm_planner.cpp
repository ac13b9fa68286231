// ArmPlanner on OMPL 1.5: a 7-D real-vector joint space (or its ProjectedStateSpace under a tilt
// constraint), a motion validator that bounds the Cartesian sweep between checks by per-joint
// lever arms, seeded samplers and planners, and a deterministic shortcutting simplifier.
#include "planning/arm_planner.h"

#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <random>
#include <tuple>

namespace evb::planning {
namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// OMPL's per-instance RNGs are seeded from a process-wide generator unless told otherwise; these
// wrappers give every sampler and planner of one request the request's seed.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};
class SeededRrtConnect : public og::RRTConnect {
 public:
  SeededRrtConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : RRTConnect(si) {
    rng_.setLocalSeed(seed);
  }
};
class SeededRrt : public og::RRT {
 public:
  SeededRrt(const ob::SpaceInformationPtr& si, std::uint32_t seed) : RRT(si) {
    rng_.setLocalSeed(seed);
  }
};

ArmConfig toConfig(const ob::State* s, bool constrained) {
  if (constrained) return ArmConfig(*s->as<ob::ConstrainedStateSpace::StateType>());
  return Eigen::Map<const ArmConfig>(s->as<ob::RealVectorStateSpace::StateType>()->values);
}
void fromConfig(const ArmConfig& q, ob::State* s, bool constrained) {
  if (constrained)
    static_cast<Eigen::Map<Eigen::VectorXd>&>(*s->as<ob::ConstrainedStateSpace::StateType>()) = q;
  else
    Eigen::Map<ArmConfig>(s->as<ob::RealVectorStateSpace::StateType>()->values) = q;
}

class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const CollisionModel& model, CheckOptions check,
           bool constrained, std::uint64_t& counter)
      : StateValidityChecker(si),
        model_(model),
        check_(std::move(check)),
        constrained_(constrained),
        counter_(counter) {}
  bool isValid(const ob::State* s) const override {
    ++counter_;
    return model_.isValid(toConfig(s, constrained_), check_);
  }

 private:
  const CollisionModel& model_;
  CheckOptions check_;
  bool constrained_;
  std::uint64_t& counter_;
};

// Straight joint segments checked every max_step_m of robot motion.
class LeverMotionValidator : public ob::MotionValidator {
 public:
  LeverMotionValidator(const ob::SpaceInformationPtr& si, const ArmPlanner& planner,
                       CheckOptions check, double step_m)
      : MotionValidator(si), planner_(planner), check_(std::move(check)), step_m_(step_m) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok =
        planner_.isSegmentValid(toConfig(s1, false), toConfig(s2, false), check_, step_m_);
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const ArmConfig a = toConfig(s1, false), b = toConfig(s2, false);
    planner_.countCheck();
    const int n = planner_.segmentSteps(a, b, step_m_);
    for (int i = 1; i <= n; ++i) {
      if (!planner_.model().isValid(a + (b - a) * (double(i) / n), check_)) {
        last_valid.second = double(i - 1) / n;
        if (last_valid.first) fromConfig(a + (b - a) * last_valid.second, last_valid.first, false);
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

 private:
  const ArmPlanner& planner_;
  CheckOptions check_;
  double step_m_;
};

// Along the manifold: the discrete geodesic of the constrained space, and every straight joint
// segment between its states checked like LeverMotionValidator (this is the path that is run).
class GeodesicMotionValidator : public ob::MotionValidator {
 public:
  GeodesicMotionValidator(const ob::SpaceInformationPtr& si, const ArmPlanner& planner,
                          CheckOptions check, double step_m)
      : MotionValidator(si),
        planner_(planner),
        check_(std::move(check)),
        step_m_(step_m),
        space_(si->getStateSpace()->as<ob::ConstrainedStateSpace>()) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    std::pair<ob::State*, double> unused{nullptr, 0.0};
    return checkMotion(s1, s2, unused);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    std::vector<ob::State*> geodesic;
    const bool reached = space_->discreteGeodesic(s1, s2, true, &geodesic);
    std::size_t good = geodesic.empty() ? 0 : 1;
    while (good < geodesic.size() &&
           planner_.isSegmentValid(toConfig(geodesic[good - 1], true),
                                   toConfig(geodesic[good], true), check_, step_m_))
      ++good;
    const bool ok = reached && good == geodesic.size() && !geodesic.empty();
    if (!ok && last_valid.first && good > 0) {
      si_->copyState(last_valid.first, geodesic[good - 1]);
      last_valid.second = double(good - 1) / std::max<std::size_t>(1, geodesic.size() - 1);
    }
    for (ob::State* s : geodesic) space_->freeState(s);
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

 private:
  const ArmPlanner& planner_;
  CheckOptions check_;
  double step_m_;
  const ob::ConstrainedStateSpace* space_;
};

// f(q) = (u . z_E, v . z_E) with u, v orthogonal to the reference axis: zero when the cup axis is
// on the reference axis. The Jacobian comes from the tool's angular Jacobian: dz/dq_j = w_j x z.
class TiltConstraint : public ob::Constraint {
 public:
  TiltConstraint(const Kinematics& kin, const Eigen::Vector3d& axis_B)
      : Constraint(kArmDof, 2), kin_(kin) {
    const Eigen::Vector3d a = axis_B.normalized();
    u_ = a.unitOrthogonal();
    v_ = a.cross(u_);
  }
  void function(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::VectorXd> out) const override {
    const Eigen::Vector3d z = kin_.toolPose(ArmConfig(x)).linear().col(2);
    out[0] = u_.dot(z);
    out[1] = v_.dot(z);
  }
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::MatrixXd> out) const override {
    const ArmConfig q(x);
    const Eigen::Vector3d z = kin_.toolPose(q).linear().col(2);
    const auto J = kin_.jacobian(q, kin_.toolLink());
    for (int j = 0; j < kArmDof; ++j) {
      const Eigen::Vector3d dz = J.block<3, 1>(0, j).cross(z);
      out(0, j) = u_.dot(dz);
      out(1, j) = v_.dot(dz);
    }
  }

 private:
  const Kinematics& kin_;
  Eigen::Vector3d u_, v_;
};

// Projects q onto the constraint without leaving the joint limits. OMPL's projection takes the
// least-norm Newton step, which moves a joint that stands at its limit (a carrying pose often
// does) past it; clamping and projecting again moves the other joints instead.
bool projectWithinLimits(const TiltConstraint& constraint, const Kinematics& kin,
                         Eigen::VectorXd& x) {
  constexpr int kRounds = 8;
  for (int round = 0; round < kRounds; ++round) {
    if (!constraint.project(x)) return false;
    if (kin.withinLimits(ArmConfig(x))) return true;
    x = kin.clampToLimits(ArmConfig(x));
  }
  return false;
}

ArmPlanResult failure(ArmFailure reason, std::string message, Clock::time_point t0) {
  ArmPlanResult r;
  r.failure = reason;
  r.message = std::move(message);
  r.total_time_s = secondsSince(t0);
  return r;
}

std::string contactText(const CollisionModel& model, const ArmConfig& q, const CheckOptions& c) {
  if (!model.kinematics().withinLimits(q)) return "outside the joint limits";
  const auto contact = model.findContact(q, c);
  return contact ? contact->a + " touches " + contact->b : "valid";
}

// Greedy shortcutting: from each kept waypoint jump to the farthest one reachable in a straight
// (or geodesic) valid motion. Deterministic and usually removes all RRT detours.
template <typename MotionOk>
std::vector<std::size_t> greedyShortcut(std::size_t n, const MotionOk& motion_ok) {
  std::vector<std::size_t> keep{0};
  std::size_t i = 0;
  while (i + 1 < n) {
    std::size_t j = n - 1;
    while (j > i + 1 && !motion_ok(i, j)) --j;
    keep.push_back(j);
    i = j;
  }
  return keep;
}

}  // namespace

ArmPlanner::ArmPlanner(const CollisionModel& model) : model_(model) {
  // OMPL's informational messages (one per solve) would flood the logs.
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
}
ArmPlanner::~ArmPlanner() = default;

int ArmPlanner::segmentSteps(const ArmConfig& a, const ArmConfig& b, double max_step_m) const {
  const ArmConfig lever = model_.kinematics().leverArms(model_.heldPartRadius());
  const double sweep = lever.dot((b - a).cwiseAbs());
  return std::max(1, static_cast<int>(std::ceil(sweep / max_step_m)));
}

bool ArmPlanner::isSegmentValid(const ArmConfig& a, const ArmConfig& b, const CheckOptions& check,
                                double max_step_m) const {
  ++checks_;
  const int n = segmentSteps(a, b, max_step_m);
  if (!model_.isValid(b, check)) return false;
  // Coarse-to-fine order: a blocked segment is usually found after a few checks.
  for (int stride = 1 << 20; stride >= 1; stride >>= 1) {
    if (stride >= n) continue;
    for (int i = stride; i < n; i += stride) {
      if ((i / stride) % 2 == 0 && stride * 2 < n) continue;  // done at a coarser level
      if (!model_.isValid(a + (b - a) * (double(i) / n), check)) return false;
    }
  }
  return true;
}

double ArmPlanner::maxTilt(const std::vector<ArmConfig>& path, const Eigen::Vector3d& axis_B,
                           double sample_rad) const {
  const Kinematics& kin = model_.kinematics();
  const Eigen::Vector3d axis = axis_B.normalized();
  double worst = 0.0;
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (k == 0) {
      worst = angleBetween(kin.toolPose(path[0]).linear().col(2), axis);
      continue;
    }
    const ArmConfig& a = path[k - 1];
    const ArmConfig& b = path[k];
    const int n = std::max(1, int(std::ceil((b - a).cwiseAbs().maxCoeff() / sample_rad)));
    for (int i = 1; i <= n; ++i) {
      const ArmConfig q = a + (b - a) * (double(i) / n);
      worst = std::max(worst, angleBetween(kin.toolPose(q).linear().col(2), axis));
    }
  }
  return worst;
}

ArmPlanResult ArmPlanner::plan(const ArmPlanRequest& request) const {
  const auto t0 = Clock::now();
  const Kinematics& kin = model_.kinematics();
  const double step_m =
      request.max_step_m > 0.0 ? request.max_step_m : std::max(model_.options().margin_m, 1e-3);
  if (!request.start.allFinite() || !request.goal.allFinite() || !(request.time_limit_s > 0.0))
    return failure(ArmFailure::kInvalidInput, "start/goal not finite or time limit <= 0", t0);
  if (!kin.withinLimits(request.start, 1e-6))
    return failure(ArmFailure::kInvalidInput, "start outside the joint limits", t0);
  if (!kin.withinLimits(request.goal, 1e-6))
    return failure(ArmFailure::kInvalidInput, "goal outside the joint limits", t0);
  const ArmConfig start = kin.clampToLimits(request.start);
  const ArmConfig goal = kin.clampToLimits(request.goal);
  if (!model_.isValid(start, request.check))
    return failure(ArmFailure::kStartInCollision,
                   "start: " + contactText(model_, start, request.check), t0);
  if (!model_.isValid(goal, request.check))
    return failure(ArmFailure::kGoalInCollision,
                   "goal: " + contactText(model_, goal, request.check), t0);

  const bool projected =
      request.orientation && request.orientation->mode == OrientationMode::kProjected;
  const auto seed32 = static_cast<std::uint32_t>(request.seed ^ (request.seed >> 32));
  if (request.orientation) {
    const Eigen::Vector3d axis = request.orientation->axis_B.normalized();
    const double tilt_start = angleBetween(kin.toolPose(start).linear().col(2), axis);
    const double tilt_goal = angleBetween(kin.toolPose(goal).linear().col(2), axis);
    if (tilt_start > request.orientation->tolerance_rad ||
        tilt_goal > request.orientation->tolerance_rad)
      return failure(ArmFailure::kConstraintNotSatisfiable,
                     "cup axis tilt at start " + std::to_string(tilt_start * 180 / M_PI) +
                         " deg, at goal " + std::to_string(tilt_goal * 180 / M_PI) +
                         " deg exceeds the tolerance",
                     t0);
  }

  // The ambient joint space with the joint limits as bounds (joint 5 narrowed for the workaround).
  auto space = std::make_shared<ob::RealVectorStateSpace>(kArmDof);
  ob::RealVectorBounds bounds(kArmDof);
  for (int j = 0; j < kArmDof; ++j) {
    bounds.setLow(j, kin.limits().lower_rad[j]);
    bounds.setHigh(j, kin.limits().upper_rad[j]);
  }
  if (request.orientation && request.orientation->mode == OrientationMode::kJoint5Limit) {
    constexpr double kSlack = 0.15;
    bounds.setLow(4, std::max(bounds.low[4], std::min(start[4], goal[4]) - kSlack));
    bounds.setHigh(4, std::min(bounds.high[4], std::max(start[4], goal[4]) + kSlack));
  }
  space->setBounds(bounds);
  space->setStateSamplerAllocator([seed32](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(s, seed32);
  });

  ob::StateSpacePtr planning_space = space;
  std::shared_ptr<ob::ProjectedStateSpace> css;
  std::shared_ptr<TiltConstraint> constraint;
  ob::SpaceInformationPtr si;
  if (projected) {
    constraint = std::make_shared<TiltConstraint>(kin, request.orientation->axis_B);
    css = std::make_shared<ob::ProjectedStateSpace>(space, constraint);
    css->setDelta(0.03);
    ob::ProjectedStateSpace* raw = css.get();
    css->setStateSamplerAllocator(
        [raw, space, seed32](const ob::StateSpace*) -> ob::StateSamplerPtr {
          return std::make_shared<ob::ProjectedStateSampler>(
              raw, std::make_shared<SeededSampler>(space.get(), seed32));
        });
    planning_space = css;
    si = std::make_shared<ob::ConstrainedSpaceInformation>(css);
    si->setMotionValidator(
        std::make_shared<GeodesicMotionValidator>(si, *this, request.check, step_m));
  } else {
    si = std::make_shared<ob::SpaceInformation>(space);
    si->setMotionValidator(
        std::make_shared<LeverMotionValidator>(si, *this, request.check, step_m));
  }
  si->setStateValidityChecker(
      std::make_shared<Validity>(si, model_, request.check, projected, checks_));
  si->setup();

  // Start and goal on the manifold (IK solutions are within its tolerance, not exactly on it).
  ArmConfig start_m = start, goal_m = goal;
  if (projected) {
    Eigen::VectorXd x = start;
    if (!projectWithinLimits(*constraint, kin, x))
      return failure(ArmFailure::kConstraintNotSatisfiable,
                     "start does not project within the joint limits", t0);
    start_m = x;
    x = goal;
    if (!projectWithinLimits(*constraint, kin, x))
      return failure(ArmFailure::kConstraintNotSatisfiable,
                     "goal does not project within the joint limits", t0);
    goal_m = x;
    for (const auto& [name, q, q_m] :
         {std::tuple{"start", &start, &start_m}, std::tuple{"goal", &goal, &goal_m}}) {
      // Within the limits already (projectWithinLimits): what is left is contact.
      std::string why;
      if (!model_.isValid(*q_m, request.check))
        why = contactText(model_, *q_m, request.check);
      else if (!isSegmentValid(*q, *q_m, request.check, step_m))
        why = "the move onto it collides";
      if (!why.empty())
        return failure(ArmFailure::kConstraintNotSatisfiable,
                       std::string(name) + " projected onto the constraint is invalid: " + why, t0);
    }
  }

  ob::ScopedState<> s_start(planning_space), s_goal(planning_space);
  fromConfig(start_m, s_start.get(), projected);
  fromConfig(goal_m, s_goal.get(), projected);

  // Most arm motions between poses above the tray are free in a straight line (or geodesic):
  // try that before growing trees.
  if (si->checkMotion(s_start.get(), s_goal.get())) {
    ArmPlanResult direct;
    direct.path.push_back(start);
    if (projected) {
      std::vector<ob::State*> geodesic;
      css->discreteGeodesic(s_start.get(), s_goal.get(), true, &geodesic);
      for (ob::State* s : geodesic) {
        direct.path.push_back(toConfig(s, true));
        css->freeState(s);
      }
    }
    direct.path.push_back(goal);
    if (!projected) direct.path.erase(direct.path.begin() + 1, direct.path.end() - 1);
    if (request.orientation) {
      direct.max_tilt_rad = maxTilt(direct.path, request.orientation->axis_B);
      if (direct.max_tilt_rad > request.orientation->tolerance_rad) {
        direct.failure = ArmFailure::kConstraintNotSatisfiable;
        direct.message =
            "path tilts the cup by " + std::to_string(direct.max_tilt_rad * 180 / M_PI) + " deg";
      }
    }
    direct.total_time_s = secondsSince(t0);
    direct.plan_time_s = direct.total_time_s;
    if (direct.ok() || !request.orientation ||
        request.orientation->mode != OrientationMode::kJoint5Limit)
      return direct;
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(s_start, s_goal);
  ob::PlannerPtr planner;
  if (request.planner == PlannerType::kRrtConnect)
    planner = std::make_shared<SeededRrtConnect>(si, seed32);
  else {
    auto rrt = std::make_shared<SeededRrt>(si, seed32);
    // Shorter extensions than OMPL's default (a fifth of the space's extent, ~2.8 rad) keep
    // each motion check cheap; a higher goal bias helps the single tree to finish.
    rrt->setRange(0.3);
    rrt->setGoalBias(0.1);
    planner = rrt;
  }
  planner->setProblemDefinition(pdef);
  planner->setup();
  const auto t_solve = Clock::now();
  // The check budget ends the search, not the clock, so that the same request gives the same
  // answer on a loaded machine; the time limit only guards against a budget set too high.
  const std::uint64_t checks_at_start = checks_;
  const std::uint64_t budget = request.max_checks;
  const ob::PlannerStatus status = planner->solve(ob::plannerOrTerminationCondition(
      ob::timedPlannerTerminationCondition(request.time_limit_s),
      ob::PlannerTerminationCondition(
          [this, checks_at_start, budget] { return checks_ - checks_at_start >= budget; })));
  ArmPlanResult result;
  result.plan_time_s = secondsSince(t_solve);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    result.failure = ArmFailure::kNoPlanInTime;
    result.message = "no path within " + std::to_string(checks_ - checks_at_start) +
                     " collision checks in " + std::to_string(secondsSince(t_solve)) + " s (" +
                     status.asString() + ")";
    spdlog::debug("arm plan: {}", result.message);
    result.total_time_s = secondsSince(t0);
    return result;
  }
  auto& solution = *pdef->getSolutionPath()->as<og::PathGeometric>();
  std::vector<ob::State*>& states = solution.getStates();

  // Shortcut with the same motion checks the planner used.
  std::vector<std::size_t> keep(states.size());
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = i;
  if (request.simplify && states.size() > 2)
    keep = greedyShortcut(states.size(), [&](std::size_t i, std::size_t j) {
      return si->checkMotion(states[i], states[j]);
    });

  if (projected) {
    // The dense path along the manifold between the kept states, as the validator checked it.
    result.path.push_back(start);
    for (std::size_t k = 0; k < keep.size(); ++k) {
      if (k == 0) {
        result.path.push_back(toConfig(states[keep[0]], true));
        continue;
      }
      std::vector<ob::State*> geodesic;
      css->discreteGeodesic(states[keep[k - 1]], states[keep[k]], true, &geodesic);
      for (std::size_t g = 1; g < geodesic.size(); ++g)
        result.path.push_back(toConfig(geodesic[g], true));
      for (ob::State* s : geodesic) css->freeState(s);
    }
    result.path.push_back(goal);
  } else {
    for (std::size_t k : keep) result.path.push_back(toConfig(states[k], false));
    // A few seeded random shortcuts between points inside segments smooth the rest.
    if (request.simplify && result.path.size() > 2) {
      std::mt19937_64 rng(request.seed * 0x9E3779B97F4A7C15ull + 7);
      for (int attempt = 0; attempt < 8 && result.path.size() > 2; ++attempt) {
        const std::size_t n_seg = result.path.size() - 1;
        std::uniform_int_distribution<std::size_t> pick(0, n_seg - 1);
        std::size_t sa = pick(rng), sb = pick(rng);
        if (sa == sb) continue;
        if (sa > sb) std::swap(sa, sb);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        const double ta = u(rng), tb = u(rng);
        const ArmConfig qa = result.path[sa] + ta * (result.path[sa + 1] - result.path[sa]);
        const ArmConfig qb = result.path[sb] + tb * (result.path[sb + 1] - result.path[sb]);
        if (!isSegmentValid(qa, qb, request.check, step_m)) continue;
        std::vector<ArmConfig> shorter(result.path.begin(), result.path.begin() + sa + 1);
        shorter.push_back(qa);
        shorter.push_back(qb);
        shorter.insert(shorter.end(), result.path.begin() + sb + 1, result.path.end());
        result.path = std::move(shorter);
      }
    }
  }
  if (request.orientation) {
    result.max_tilt_rad = maxTilt(result.path, request.orientation->axis_B);
    if (result.max_tilt_rad > request.orientation->tolerance_rad) {
      result.failure = ArmFailure::kConstraintNotSatisfiable;
      result.message = "path tilts the cup by " + std::to_string(result.max_tilt_rad * 180 / M_PI) +
                       " deg (tolerance " +
                       std::to_string(request.orientation->tolerance_rad * 180 / M_PI) + ")";
    }
  }
  result.total_time_s = secondsSince(t0);
  return result;
}

ArmPlanResult ArmPlanner::planCartesian(const CartesianRequest& request) const {
  const auto t0 = Clock::now();
  const Kinematics& kin = model_.kinematics();
  if (!request.start.allFinite() || !request.X_BE_goal.matrix().allFinite() ||
      !(request.step_m > 0.0))
    return failure(ArmFailure::kInvalidInput, "non-finite Cartesian request", t0);
  const double step_m = std::max(model_.options().margin_m, 1e-3);
  const Eigen::Isometry3d X0 = kin.toolPose(request.start);
  const Eigen::Vector3d p0 = X0.translation(), p1 = request.X_BE_goal.translation();
  const Eigen::Quaterniond r0(X0.linear()), r1(request.X_BE_goal.linear());
  const double length = (p1 - p0).norm();
  const double angle = r0.angularDistance(r1);
  const int n =
      std::max(1, static_cast<int>(std::ceil(std::max(length / request.step_m, angle / 0.02))));
  const auto checkAt = [&](double t_from_start) -> const CheckOptions& {
    if (request.contact_at_start && t_from_start * length <= request.contact_zone_m + 1e-9)
      return request.contact_check;
    if (request.contact_at_goal && (1.0 - t_from_start) * length <= request.contact_zone_m + 1e-9)
      return request.contact_check;
    return request.check;
  };
  if (!model_.isValid(request.start, checkAt(0.0)))
    return failure(ArmFailure::kStartInCollision,
                   "Cartesian start: " + contactText(model_, request.start, checkAt(0.0)), t0);
  ArmPlanResult result;
  result.path.push_back(request.start);
  IkOptions ik;
  ik.max_seeds = 1;
  ik.max_solutions = 1;
  ik.position_tolerance_m = 1e-5;
  ik.orientation_tolerance_rad = 1e-4;
  ik.nullspace_gain = 0.05;
  ArmConfig q = request.start;
  for (int i = 1; i <= n; ++i) {
    const double t = double(i) / n;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = p0 + t * (p1 - p0);
    X.linear() = r0.slerp(t, r1).toRotationMatrix();
    const auto stop = [&](ArmFailure reason, std::string message) {
      ArmPlanResult out = failure(reason, std::move(message), t0);
      if (request.keep_valid_prefix) out.path = std::move(result.path);
      return out;
    };
    const IkResult r = kin.solveIk(X, q, ik);
    if (!r.ok)
      return stop(ArmFailure::kNoIk,
                  "Cartesian line leaves the workspace at " + std::to_string(t * length) + " m");
    if ((r.q - q).cwiseAbs().maxCoeff() > request.max_joint_step_rad)
      return stop(ArmFailure::kCartesianPathBlocked,
                  "Cartesian line needs a joint jump (singularity or limit) at " +
                      std::to_string(t * length) + " m");
    // The stricter of the two ends' rules applies to a segment that crosses the zone border.
    const CheckOptions& c = checkAt(request.contact_at_start ? double(i - 1) / n : t);
    if (!isSegmentValid(q, r.q, c, step_m))
      return stop(ArmFailure::kCartesianPathBlocked, "Cartesian line blocked at " +
                                                         std::to_string(t * length) +
                                                         " m: " + contactText(model_, r.q, c));
    q = r.q;
    result.path.push_back(q);
  }
  result.total_time_s = secondsSince(t0);
  result.plan_time_s = result.total_time_s;
  return result;
}

}  // namespace evb::planning
