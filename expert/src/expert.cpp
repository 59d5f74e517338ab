// Per-problem expert pipeline and its independent verification.
#include "fmp/expert/expert.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/rng.h"
#include "fmp/core/settings_fields.h"

namespace fmp::expert {

const char* expertStatusName(ExpertStatus status) {
  switch (status) {
    case ExpertStatus::Success:
      return "success";
    case ExpertStatus::SeedFailed:
      return "seed_failed";
    case ExpertStatus::OptimizerFailed:
      return "optimizer_failed";
    case ExpertStatus::VerificationFailed:
      return "verification_failed";
    case ExpertStatus::Timeout:
      return "timeout";
    case ExpertStatus::Error:
      return "error";
  }
  return "unknown";
}

nlohmann::json ExpertSettings::toJson() const {
  nlohmann::json j = settings::toJson(*this);
  j["checker"] = checkerKindName(checker);
  return j;
}

ExpertSettings ExpertSettings::fromJson(const nlohmann::json& j) {
  // A field the JSON lacks keeps its default (files written before the field existed load).
  ExpertSettings s = settings::fromJson<ExpertSettings>(j, "expert settings JSON");
  if (j.contains("checker")) {
    if (!j["checker"].is_string())
      throw Error("expert settings JSON: /checker: expected a string, got " + j["checker"].dump());
    s.checker = parseCheckerKind(j["checker"].get<std::string>(), "expert settings JSON: /checker");
  }
  return s;
}

std::string ExpertSettings::configHash() const { return contentHash(toJson().dump()); }

Verification verifyTrajectory(CollisionChecker& world, const JointPath& path,
                              const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                              double max_step_rad, double resolution_rad) {
  Verification v;
  const RobotModel& robot = world.robot();
  if (path.size() < 2) {
    v.reason = "fewer than 2 waypoints";
    return v;
  }
  if ((path.front() - start).cwiseAbs().maxCoeff() > 1e-9) {
    v.reason = "first waypoint differs from the start";
    return v;
  }
  if ((path.back() - goal).cwiseAbs().maxCoeff() > 1e-9) {
    v.reason = "last waypoint differs from the goal";
    return v;
  }
  for (size_t t = 0; t < path.size(); ++t) {
    if (const int j = robot.jointOutsideLimits(path[t]); j >= 0) {
      v.reason =
          "waypoint " + std::to_string(t) + " outside the limits of joint " + std::to_string(j);
      return v;
    }
    // Ipopt meets linear bounds to its constraint tolerance (1e-4); more is a real violation.
    if (t > 0 && (path[t] - path[t - 1]).cwiseAbs().maxCoeff() > max_step_rad + 1e-4) {
      v.reason = "step " + std::to_string(t) + " exceeds the per-step bound";
      return v;
    }
  }
  v.min_clearance_m = 0.1;
  for (size_t t = 0; t < path.size(); ++t) {
    if (world.inCollision(path[t])) {
      v.reason = "waypoint " + std::to_string(t) + " in collision";
      return v;
    }
    v.min_clearance_m = std::min(v.min_clearance_m, world.sceneDistance(path[t], 0.1).distance_m);
    if (t > 0 && !world.segmentFree(path[t - 1], path[t], resolution_rad)) {
      v.reason = "segment " + std::to_string(t - 1) + "-" + std::to_string(t) + " in collision";
      return v;
    }
  }
  v.ok = true;
  return v;
}

ExpertResult solveExpert(CollisionWorld& world, const Eigen::VectorXd& start,
                         const Eigen::VectorXd& goal, const ExpertSettings& settings,
                         uint64_t problem_seed) {
  return solveExpert(world, world, start, goal, settings, problem_seed);
}

ExpertResult solveExpert(CollisionWorld& judge, CollisionChecker& world,
                         const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                         const ExpertSettings& settings, uint64_t problem_seed) {
  const bool screened = static_cast<CollisionChecker*>(&judge) != &world;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  ExpertResult result;
  // The screen rejects most bad candidates cheaply; only what it passes goes to Bullet.
  auto verify = [&](const JointPath& path) {
    const auto tv = std::chrono::steady_clock::now();
    Verification v = verifyTrajectory(world, path, start, goal, settings.optimizer.max_step_rad,
                                      settings.verify_resolution_rad);
    if (v.ok && screened) {
      v = verifyTrajectory(judge, path, start, goal, settings.optimizer.max_step_rad,
                           settings.verify_resolution_rad);
      if (!v.ok) {
        ++result.screen_rejected;
        v.reason = "Bullet rejected what the screen passed: " + v.reason;
      }
    }
    result.verify_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - tv).count();
    return v;
  };
  auto converged = [](const OptimizeResult& o) {
    return o.status == OptimizeStatus::Converged || o.status == OptimizeStatus::Acceptable;
  };
  // Every accepted path, whatever its source, meets the step bound, the S and J bounds and the
  // dense verification. Returns why a path is refused, "" when it is accepted (and stored).
  auto accept = [&](const JointPath& path, const std::string& source,
                    const std::string& detail) -> std::string {
    if (maxStep(path) > settings.optimizer.max_step_rad + 1e-9)
      return "a step exceeds the per-step bound";
    if (pathSmoothness(path) > settings.fallback_max_smoothness)
      return "smoothness above the bound";
    if (pathJerk(path) > settings.fallback_max_jerk) return "jerk above the bound";
    const Verification v = verify(path);
    if (!v.ok) return v.reason;
    result.status = ExpertStatus::Success;
    result.detail = detail;
    result.source = source;
    result.path = path;
    result.min_clearance_m = v.min_clearance_m;
    return "";
  };
  // When the optimiser gives nothing valid: blends of the optimised path and the seed resampled
  // to the same K (nearest the optimised one first), then the shortcut seed itself; resampling
  // keeps the seed's vertices.
  auto fallBack = [&](const JointPath& seed, const OptimizerSettings& os, const OptimizeResult* opt,
                      const std::string& why) {
    if (!settings.seed_fallback) return false;
    if (opt && !opt->path.empty()) {
      const JointPath base = resampleKeepingVertices(seed, static_cast<int>(opt->path.size()));
      for (double alpha : {0.75, 0.5, 0.25}) {
        JointPath blend(base.size());
        for (size_t t = 0; t < base.size(); ++t)
          blend[t] = alpha * opt->path[t] + (1.0 - alpha) * base[t];
        blend.front() = base.front();
        blend.back() = base.back();
        if (accept(blend, "blend_" + std::to_string(static_cast<int>(alpha * 100)),
                   "blend of optimised path and seed (" + why + ")")
                .empty()) {
          return true;
        }
      }
    }
    // The seed alone at half the spacing (a polyline's corners weigh a quarter in S at half steps).
    const int k = waypointCount(seed, os);
    const JointPath seed_path = resampleKeepingVertices(seed, std::min(os.waypoints, 2 * k - 1));
    return accept(seed_path, "seed", "seed fallback (" + why + ")").empty();
  };
  // Optimises one seed (then blends, then the seed itself); true when a path was accepted.
  auto optimiseSeed = [&](const JointPath& seed, OptimizerSettings os) {
    os.max_cpu_s = std::min(os.max_cpu_s, std::max(0.05, settings.problem_timeout_s - elapsed()));
    const OptimizeResult opt = optimizeTrajectory(world, seed, os);
    result.optimize_s += opt.time_s;
    result.ipopt_iterations += opt.iterations;
    result.optimizer_evaluations += opt.evaluations;
    result.optimizer_configurations += opt.configurations;
    result.waypoints = opt.waypoints;
    // An iterate cut short by the iteration or time limit is still a candidate: the
    // independent verification below decides whether it is a valid trajectory.
    if (opt.status == OptimizeStatus::Infeasible || opt.status == OptimizeStatus::Failed ||
        opt.path.empty()) {
      result.status = ExpertStatus::OptimizerFailed;
      result.detail = "Ipopt: " + opt.ipopt_status;
      return fallBack(seed, os, nullptr, result.detail);
    }
    const std::string source = converged(opt)                          ? "optimizer"
                               : opt.status == OptimizeStatus::Stalled ? "optimizer_stalled"
                               : opt.best_feasible                     ? "optimizer_best_feasible"
                                                                       : "optimizer_last_iterate";
    const std::string refused = accept(opt.path, source, "Ipopt: " + opt.ipopt_status);
    if (refused.empty()) return true;
    result.status =
        converged(opt) ? ExpertStatus::VerificationFailed : ExpertStatus::OptimizerFailed;
    result.detail = refused + " (Ipopt: " + opt.ipopt_status + ")";
    return fallBack(seed, os, &opt, "Ipopt: " + opt.ipopt_status + "; " + refused);
  };
  // A seed whose travel needs more than `waypoints` to meet the step bound: at the capped K its
  // initial guess breaks the bound (Ipopt may still shorten it, or report the NLP infeasible).
  // The shortest such seed is kept and, when every attempt failed, optimised at the K the step
  // bound needs: other seeds come first, as they are usually shorter paths.
  JointPath long_seed, long_seed_raw;
  int long_seed_k = 0;
  result.status = ExpertStatus::SeedFailed;
  // OMPL tries restart with a fresh seed at time limits that double from seed_restart_s up to
  // the planner's limit (then stay there, the schedule without restarts): RRT-Connect's time on
  // one problem is heavy-tailed (one 7-DOF cage problem: 3 of 12 seeds past 5 s, the others
  // 0.08-4.8 s), so short tries find a seed where two 5 s runs did not, and doubling (rather
  // than a Luby sequence) still reaches a long try early in a 10 s budget for a problem whose
  // tree must grow for seconds. A seed found counts against seed_attempts (the optimiser's
  // tries); planning as a whole keeps the budget it had before restarts, seed_attempts x the
  // planner's limit, and the problem budget.
  const double plan_budget_s = settings.seed_attempts * settings.planner.time_limit_s;
  double planning_s = 0;
  int optimised = 0;
  for (int attempt = 0; optimised < settings.seed_attempts; ++attempt) {
    const double left = settings.problem_timeout_s - elapsed();
    if (left <= 0) {
      result.status = ExpertStatus::Timeout;
      result.detail = "problem time budget spent after " + std::to_string(attempt) + " attempts";
      break;
    }
    if (planning_s >= plan_budget_s) break;
    result.attempts = attempt + 1;
    PlannerSettings ps = settings.planner;
    ps.seed = deriveSeed(problem_seed, {static_cast<uint64_t>(attempt)});
    ps.time_limit_s = std::min({ps.time_limit_s, left, plan_budget_s - planning_s});
    if (settings.seed_restart_s > 0) {
      ps.time_limit_s = std::min(ps.time_limit_s,
                                 settings.seed_restart_s * std::ldexp(1.0, std::min(attempt, 30)));
    }
    const auto tp = std::chrono::steady_clock::now();
    const PlanResult plan = planPath(world, start, goal, ps);
    planning_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - tp).count();
    result.plan_s += plan.plan_time_s;
    result.simplify_s += plan.simplify_time_s;
    if (plan.status != PlanStatus::Solved) {
      result.status = plan.status == PlanStatus::Timeout && elapsed() >= settings.problem_timeout_s
                          ? ExpertStatus::Timeout
                          : ExpertStatus::SeedFailed;
      result.detail = std::string("OMPL: ") + planStatusName(plan.status);
      if (plan.status == PlanStatus::InvalidStart || plan.status == PlanStatus::InvalidGoal) break;
      continue;
    }
    ++optimised;
    result.seed_raw = plan.raw;
    result.seed_simplified = plan.simplified;
    if (optimiseSeed(plan.simplified, settings.optimizer)) break;
    const int k = stepBoundCount(plan.simplified, settings.optimizer.max_step_rad,
                                 settings.optimizer.waypoints);
    if (k > settings.optimizer.waypoints && (long_seed.empty() || k < long_seed_k)) {
      long_seed = plan.simplified;
      long_seed_raw = plan.raw;
      long_seed_k = k;
    }
  }
  if (result.status != ExpertStatus::Success && result.status != ExpertStatus::Timeout &&
      !long_seed.empty() && elapsed() < settings.problem_timeout_s) {
    OptimizerSettings os = settings.optimizer;
    os.waypoints = long_seed_k;
    result.seed_raw = long_seed_raw;
    result.seed_simplified = long_seed;
    // Either way the detail says that the last try was at the step bound's K.
    optimiseSeed(long_seed, os);
    result.detail += " (the shortest long seed at K = " + std::to_string(long_seed_k) + ")";
  }
  result.total_s = elapsed();
  return result;
}

}  // namespace fmp::expert
