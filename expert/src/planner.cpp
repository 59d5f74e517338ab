// OMPL planning: joint space, checker state validity and motion validation, seeded sampler,
// shortcutting.
#include "fmp/expert/planner.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <mutex>

#include "fmp/core/error.h"
#include "fmp/core/rng.h"

namespace fmp::expert {
namespace ob = ompl::base;
namespace og = ompl::geometric;

const char* planStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::Solved:
      return "solved";
    case PlanStatus::Timeout:
      return "timeout";
    case PlanStatus::InvalidStart:
      return "invalid_start";
    case PlanStatus::InvalidGoal:
      return "invalid_goal";
  }
  return "unknown";
}

std::vector<std::string> availablePlanners() {
  return {"rrtc",     "rrt", "rrtstar", "informedrrtstar", "bitstar", "prm", "kpiece",
          "lbkpiece", "est", "sbl"};
}

void seedOmpl(uint64_t seed) {
  static std::once_flag once;
  std::call_once(once, [seed] {
    // OMPL's console follows fmp's level: -q (errors only) silences its warnings too.
    ompl::msg::setLogLevel(spdlog::get_level() >= spdlog::level::err ? ompl::msg::LOG_ERROR
                                                                     : ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(mixSeed(seed) & 0x7FFFFFFF));
  });
}

namespace {

/// Uniform sampler driven by fmp's own seeded generator, so a problem's plan depends on its
/// seed only (not on how many OMPL objects other threads created before it).
class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, uint64_t seed) : ob::StateSampler(space), rng_(seed) {}
  void sampleUniform(ob::State* state) override {
    const auto& bounds = space_->as<ob::RealVectorStateSpace>()->getBounds();
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    for (size_t i = 0; i < bounds.low.size(); ++i) {
      s->values[i] = bounds.low[i] + uniform01(rng_) * (bounds.high[i] - bounds.low[i]);
    }
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const auto& bounds = space_->as<ob::RealVectorStateSpace>()->getBounds();
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    const auto* n = near->as<ob::RealVectorStateSpace::StateType>();
    for (size_t i = 0; i < bounds.low.size(); ++i) {
      const double v = n->values[i] + (uniform01(rng_) * 2 - 1) * distance;
      s->values[i] = std::clamp(v, bounds.low[i], bounds.high[i]);
    }
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stdDev) override {
    const auto& bounds = space_->as<ob::RealVectorStateSpace>()->getBounds();
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    const auto* m = mean->as<ob::RealVectorStateSpace::StateType>();
    std::normal_distribution<double> normal(0.0, stdDev);
    for (size_t i = 0; i < bounds.low.size(); ++i)
      s->values[i] = std::clamp(m->values[i] + normal(rng_), bounds.low[i], bounds.high[i]);
  }

 private:
  Rng rng_;
};

/// OMPL's joint space, less one set-up cost: `setup()` registers a random linear projection
/// and samples states to size its cells (~0.1 ms a plan, a tenth of an easy RRT-Connect plan),
/// which only the projection-based planners (KPIECE, LBKPIECE, SBL) use.
class JointSpace : public ob::RealVectorStateSpace {
 public:
  JointSpace(unsigned dof, bool projections)
      : ob::RealVectorStateSpace(dof), projections_(projections) {}
  void registerProjections() override {
    if (projections_) ob::RealVectorStateSpace::registerProjections();
  }

 private:
  bool projections_;
};

bool usesProjection(const std::string& planner) {
  return planner == "kpiece" || planner == "lbkpiece" || planner == "sbl";
}

ob::PlannerPtr makePlanner(const std::string& name, const ob::SpaceInformationPtr& si,
                           double range) {
  // The planners with a step range take `range` (0: OMPL's default); the others refuse one, so
  // a range is never silently ignored.
  auto ranged = [range](auto planner) -> ob::PlannerPtr {
    if (range > 0) planner->setRange(range);
    return planner;
  };
  auto unranged = [range, &name](ob::PlannerPtr planner) {
    if (range > 0) {
      throw Error("planner '" + name + "' has no step range (range_rad " + std::to_string(range) +
                  "); a range applies to rrtc, rrt, rrtstar, informedrrtstar, kpiece, lbkpiece, "
                  "est and sbl");
    }
    return planner;
  };
  if (name == "rrtc") return ranged(std::make_shared<og::RRTConnect>(si));
  if (name == "rrt") return ranged(std::make_shared<og::RRT>(si));
  if (name == "rrtstar") return ranged(std::make_shared<og::RRTstar>(si));
  if (name == "informedrrtstar") return ranged(std::make_shared<og::InformedRRTstar>(si));
  if (name == "bitstar") {
    // Pruning off: OMPL 1.5's GNAT rebuilds itself whenever a removed sample was one of its
    // pivots, so pruning the 10^5 samples a fast checker makes in seconds took up to 97 s
    // inside one iterate() on a 1 s budget, with the termination condition never looked at
    // (docs/results/reliability/).
    auto b = std::make_shared<og::BITstar>(si);
    b->setPruning(false);
    return unranged(b);
  }
  if (name == "prm") return unranged(std::make_shared<og::PRM>(si));
  if (name == "kpiece") return ranged(std::make_shared<og::KPIECE1>(si));
  if (name == "lbkpiece") return ranged(std::make_shared<og::LBKPIECE1>(si));
  if (name == "est") return ranged(std::make_shared<og::EST>(si));
  if (name == "sbl") return ranged(std::make_shared<og::SBL>(si));
  std::string names;
  for (const std::string& n : availablePlanners()) names += (names.empty() ? "" : ", ") + n;
  throw Error("planner '" + name + "': unknown (choose one of " + names + ")");
}

Eigen::VectorXd toEigen(const ob::State* state, int dof) {
  const auto* s = state->as<ob::RealVectorStateSpace::StateType>();
  Eigen::VectorXd q(dof);
  for (int i = 0; i < dof; ++i) q[i] = s->values[i];
  return q;
}

/// OMPL motions checked by the checker's own segment test (one batched, coarse-to-fine call per
/// motion) at the per-joint resolution the verification uses, instead of OMPL's state-by-state
/// discrete validator.
class CheckerMotionValidator : public ob::MotionValidator {
 public:
  CheckerMotionValidator(const ob::SpaceInformationPtr& si, CollisionChecker& checker,
                         double resolution_rad)
      : ob::MotionValidator(si),
        checker_(checker),
        resolution_rad_(resolution_rad),
        dof_(checker.robot().dof()) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    if (checker_.segmentFree(toEigen(s1, dof_), toEigen(s2, dof_), resolution_rad_)) {
      ++valid_;
      return true;
    }
    ++invalid_;
    return false;
  }

  /// The planners that ask for the last valid state (KPIECE, SBL, ...) get it from a forward
  /// scan at the same resolution.
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const Eigen::VectorXd a = toEigen(s1, dof_), b = toEigen(s2, dof_);
    const int n = segmentSteps(a, b, resolution_rad_);
    for (int i = 1; i <= n; ++i) {
      if (checker_.inCollision(segmentPoint(a, b, i, n))) {
        last_valid.second = static_cast<double>(i - 1) / n;
        if (last_valid.first != nullptr)
          si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

 private:
  CollisionChecker& checker_;
  double resolution_rad_;
  int dof_;
};

}  // namespace

namespace {

/// True when every configuration of a -> b at `resolution_rad` (a excluded) keeps `clearance_m`
/// from the scene and is free of self collision.
bool segmentClear(CollisionChecker& world, const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                  double resolution_rad, double clearance_m) {
  if (clearance_m <= 0) return world.segmentFree(a, b, resolution_rad);
  const int n = segmentSteps(a, b, resolution_rad);
  std::vector<Eigen::VectorXd> qs;
  for (int i : coarseToFineOrder(n)) qs.push_back(segmentPoint(a, b, i, n));
  BatchOptions options;
  options.clearance_m = clearance_m;
  return world.checkBatch(qs, options).flagged_count == 0;
}

}  // namespace

JointPath shortcutPath(CollisionChecker& world, const JointPath& path, int iterations,
                       double resolution_rad, uint64_t seed, double clearance_m,
                       const Deadline& deadline) {
  if (path.size() < 3 || iterations <= 0) return path;
  JointPath p = path;
  Rng rng(seed);
  for (int it = 0; it < iterations && p.size() > 2 && !deadline.passed(); ++it) {
    // Pick two points on the path (segment index + fraction) and try to join them directly.
    const size_t segs = p.size() - 1;
    size_t i = static_cast<size_t>(rng() % segs), j = static_cast<size_t>(rng() % segs);
    if (i == j) continue;
    if (i > j) std::swap(i, j);
    const double ui = uniform01(rng), uj = uniform01(rng);
    const Eigen::VectorXd a = p[i] + ui * (p[i + 1] - p[i]);
    const Eigen::VectorXd b = p[j] + uj * (p[j + 1] - p[j]);
    double before = (a - p[i + 1]).norm() + (p[j] - b).norm();
    for (size_t k = i + 1; k < j; ++k) before += (p[k + 1] - p[k]).norm();
    if ((b - a).norm() >= before - 1e-9) continue;
    if (!segmentClear(world, a, b, resolution_rad, clearance_m)) continue;
    JointPath next(p.begin(), p.begin() + static_cast<long>(i) + 1);
    if ((a - p[i]).norm() > 1e-9) next.push_back(a);
    if ((b - p[j + 1]).norm() > 1e-9) next.push_back(b);
    next.insert(next.end(), p.begin() + static_cast<long>(j) + 1, p.end());
    p = std::move(next);
  }
  return p;
}

double effectiveRangeRad(const PlannerSettings& settings) {
  if (settings.range_rad > 0) return settings.range_rad;
  return settings.planner == "rrtc" ? kRrtcRangeRad : 0.0;
}

PlanResult planPath(CollisionChecker& world, const Eigen::VectorXd& start,
                    const Eigen::VectorXd& goal, const PlannerSettings& settings) {
  const RobotModel& robot = world.robot();
  const int dof = robot.dof();
  robot.checkConfiguration(start, 1e-6);
  robot.checkConfiguration(goal, 1e-6);
  PlanResult result;
  if (world.inCollision(start)) {
    result.status = PlanStatus::InvalidStart;
    return result;
  }
  if (world.inCollision(goal)) {
    result.status = PlanStatus::InvalidGoal;
    return result;
  }
  auto space =
      std::make_shared<JointSpace>(static_cast<unsigned>(dof), usesProjection(settings.planner));
  ob::RealVectorBounds bounds(static_cast<unsigned>(dof));
  for (int i = 0; i < dof; ++i) {
    bounds.setLow(static_cast<unsigned>(i), robot.lowerLimits()[i]);
    bounds.setHigh(static_cast<unsigned>(i), robot.upperLimits()[i]);
  }
  space->setBounds(bounds);
  const uint64_t seed = settings.seed;
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
  og::SimpleSetup setup(space);
  setup.setStateValidityChecker(
      [&world, dof](const ob::State* s) { return !world.inCollision(toEigen(s, dof)); });
  // OMPL's resolution is a fraction of the space's maximum extent, not radians (kept for the
  // planners that interpolate states themselves; motions go to the checker's segment test).
  setup.getSpaceInformation()->setStateValidityCheckingResolution(settings.motion_resolution_rad /
                                                                  space->getMaximumExtent());
  setup.getSpaceInformation()->setMotionValidator(std::make_shared<CheckerMotionValidator>(
      setup.getSpaceInformation(), world, settings.motion_resolution_rad));
  ob::ScopedState<> s(space), g(space);
  for (int i = 0; i < dof; ++i) {
    s[static_cast<unsigned>(i)] = start[i];
    g[static_cast<unsigned>(i)] = goal[i];
  }
  setup.setStartAndGoalStates(s, g);
  setup.setPlanner(
      makePlanner(settings.planner, setup.getSpaceInformation(), effectiveRangeRad(settings)));
  setup.setup();
  const auto t0 = std::chrono::steady_clock::now();
  const bool capped = settings.deadline.remainingS() < settings.time_limit_s;
  const double time_limit_s = std::min(settings.time_limit_s, settings.deadline.remainingS());
  // The condition is evaluated in the planner's own loop. OMPL's solve(seconds) uses a watcher
  // thread for limits of 1 s and more, whose start and join cost about as much as planning an
  // easy problem (measured: 1.13 ms wall for 0.52 ms of CPU, bench/planner_bench).
  const ob::PlannerStatus status =
      time_limit_s > 0 ? setup.solve(ob::timedPlannerTerminationCondition(time_limit_s))
                       : ob::PlannerStatus(ob::PlannerStatus::TIMEOUT);
  result.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Stopped by the task's deadline rather than by its own time limit: a timeout, even when an
  // anytime planner (BIT*) holds a path by then. Otherwise whether such a task counts as solved
  // would depend on the milliseconds between the deadline and the planner's last check.
  const bool stopped_by_deadline = capped && settings.deadline.passed();
  if (status != ob::PlannerStatus::EXACT_SOLUTION || stopped_by_deadline) {
    result.status = PlanStatus::Timeout;
    return result;
  }
  const og::PathGeometric& path = setup.getSolutionPath();
  for (unsigned i = 0; i < static_cast<unsigned>(path.getStateCount()); ++i)
    result.raw.push_back(toEigen(path.getState(i), dof));
  const auto t1 = std::chrono::steady_clock::now();
  result.simplified =
      shortcutPath(world, result.raw, settings.shortcut_iterations, settings.motion_resolution_rad,
                   mixSeed(seed ^ 0x5C0DE), settings.shortcut_clearance_m, settings.deadline);
  result.simplify_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  result.status = PlanStatus::Solved;
  return result;
}

}  // namespace fmp::expert
