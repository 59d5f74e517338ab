// The expert: OMPL seed -> Ipopt optimisation -> independent dense verification, per problem.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "fmp/core/collision_checker.h"
#include "fmp/core/collision_world.h"
#include "fmp/expert/optimizer.h"
#include "fmp/expert/planner.h"

namespace fmp::expert {

/// Everything that determines an expert trajectory; stored with every row it produces.
struct ExpertSettings {
  /// The seed planner; shortcuts keep 1.5 cm, half a centimetre above d_safe.
  PlannerSettings planner = [] {
    PlannerSettings p;
    p.shortcut_clearance_m = 0.015;
    return p;
  }();
  OptimizerSettings optimizer;
  /// OMPL seeds handed to Ipopt (another when Ipopt fails). When all fail, the shortest seed
  /// whose travel needs more than optimizer.waypoints to meet the step bound (stepBoundCount) is
  /// optimised once more at the K it needs.
  int seed_attempts{3};
  /// OMPL tries restart with a fresh seed after seed_restart_s × 2^try (0.5, 1, 2, 4 s), each at
  /// most planner.time_limit_s, all together at most seed_attempts × planner.time_limit_s (0 = one
  /// try of planner.time_limit_s per attempt, no restarts).
  double seed_restart_s{0.5};
  double problem_timeout_s{10.0};  ///< whole problem budget (planning + optimisation)
  double verify_resolution_rad{0.01};
  uint64_t run_seed{1};  ///< per-problem seeds derive from (run_seed, problem id)
  /// Checker of the hot loops (planning, shortcutting, optimiser constraints, the pre-check of
  /// every candidate); the stored trajectory is always verified by Bullet.
  CheckerKind checker{CheckerKind::Spheres};
  /// When the optimiser yields nothing valid, try blends of its path and the seed (75, 50, 25 %
  /// optimised; sources "blend_75", ...), then the shortcut seed resampled to K waypoints
  /// (vertices kept; source "seed"); each must meet the step bound, the smoothness bounds below
  /// and the same verification.
  /// Bounds on S (rad/step²) and J (rad/step³) at the dataset step that every accepted path
  /// meets, whatever its source.
  bool seed_fallback{true};
  double fallback_max_smoothness{0.01};
  double fallback_max_jerk{0.01};

  /// The one list of the fields (the checker, an enum, is written by name beside it): toJson,
  /// fromJson and the settings hash walk it (fmp/core/settings_fields.h).
  template <class Self, class Visit>
  static void fields(Self& s, Visit&& visit) {
    visit("/planner/name", s.planner.planner);
    visit("/planner/time_limit_s", s.planner.time_limit_s);
    visit("/planner/motion_resolution_rad", s.planner.motion_resolution_rad);
    visit("/planner/range_rad", s.planner.range_rad);
    visit("/planner/shortcut_iterations", s.planner.shortcut_iterations);
    visit("/planner/shortcut_clearance_m", s.planner.shortcut_clearance_m);
    visit("/optimizer/waypoints", s.optimizer.waypoints);
    visit("/optimizer/waypoint_spacing_rad", s.optimizer.waypoint_spacing_rad);
    visit("/optimizer/min_waypoints", s.optimizer.min_waypoints);
    visit("/optimizer/acceleration_weight", s.optimizer.acceleration_weight);
    visit("/optimizer/safety_distance_m", s.optimizer.safety_distance_m);
    visit("/optimizer/active_distance_m", s.optimizer.active_distance_m);
    visit("/optimizer/max_step_rad", s.optimizer.max_step_rad);
    visit("/optimizer/corridor_rad", s.optimizer.corridor_rad);
    visit("/optimizer/check_resolution_rad", s.optimizer.check_resolution_rad);
    visit("/optimizer/softmin_m", s.optimizer.softmin_m);
    visit("/optimizer/keep_initial_clearance", s.optimizer.keep_initial_clearance);
    visit("/optimizer/max_iterations", s.optimizer.max_iterations);
    visit("/optimizer/acceptable_iterations", s.optimizer.acceptable_iterations);
    visit("/optimizer/tolerance", s.optimizer.tolerance);
    visit("/optimizer/stall_window", s.optimizer.stall_window);
    visit("/optimizer/stall_gap", s.optimizer.stall_gap);
    visit("/optimizer/max_cpu_s", s.optimizer.max_cpu_s);
    visit("/seed_attempts", s.seed_attempts);
    visit("/seed_restart_s", s.seed_restart_s);
    visit("/problem_timeout_s", s.problem_timeout_s);
    visit("/verify_resolution_rad", s.verify_resolution_rad);
    visit("/run_seed", s.run_seed);
    visit("/seed_fallback", s.seed_fallback);
    visit("/fallback_max_smoothness", s.fallback_max_smoothness);
    visit("/fallback_max_jerk", s.fallback_max_jerk);
  }
  nlohmann::json toJson() const;
  static ExpertSettings fromJson(const nlohmann::json& json);
  /// Hash of the settings that change results (not of time budgets' wall clock effects).
  std::string configHash() const;
};

enum class ExpertStatus {
  Success,
  SeedFailed,
  OptimizerFailed,
  VerificationFailed,
  Timeout,
  Error
};

/// "success", "seed_failed", "optimizer_failed", "verification_failed", "timeout", "error".
const char* expertStatusName(ExpertStatus status);

/// Why a trajectory fails the independent check ("" when it passes).
struct Verification {
  bool ok{false};
  std::string reason;
  double min_clearance_m{0.0};  ///< scene clearance over the waypoints (capped at 0.1 m)
};

/// Dense check independent of the optimiser: endpoints equal start/goal, joint limits, the
/// per-step bound, and no collision (scene or self) at every waypoint and along every segment
/// at `resolution_rad`.
Verification verifyTrajectory(CollisionChecker& world, const JointPath& path,
                              const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                              double max_step_rad, double resolution_rad);

struct ExpertResult {
  ExpertStatus status{ExpertStatus::Error};
  std::string detail;         ///< reason of a failure, Ipopt status, ...
  JointPath path;             ///< accepted trajectory (empty unless success)
  JointPath seed_raw;         ///< the OMPL path of the last attempt, as planned
  JointPath seed_simplified;  ///< after shortcutting
  int attempts{0};            ///< OMPL tries (restarts included)
  int ipopt_iterations{0};
  int optimizer_evaluations{0};         ///< clearance-row evaluations, summed over attempts
  int64_t optimizer_configurations{0};  ///< sub-samples that needed witnesses, summed
  int waypoints{0};                     ///< K of the last optimisation
  double plan_s{0.0}, simplify_s{0.0}, optimize_s{0.0}, verify_s{0.0}, total_s{0.0};
  double min_clearance_m{0.0};
  /// Candidates the screen checker verified as free that Bullet then rejected (0 for a
  /// conservative sphere model); such a candidate is never stored.
  int screen_rejected{0};
  /// Where an accepted path came from: "optimizer" (converged), "optimizer_stalled" (the best
  /// feasible point when the stall rule stopped Ipopt), "optimizer_best_feasible" or
  /// "optimizer_last_iterate" (cut short, verified), "blend_75" / "blend_50" / "blend_25"
  /// (optimised path and seed mixed), "seed" (the fallback); "" otherwise.
  std::string source;
};

/// Solves one problem in the current scene with seed `problem_seed`: `screen` serves the hot
/// loops and pre-verifies each candidate; `judge` (Bullet) verifies it densely before it is
/// accepted. Both must hold the same scene; `screen` may be `judge` itself.
ExpertResult solveExpert(CollisionWorld& judge, CollisionChecker& screen,
                         const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                         const ExpertSettings& settings, uint64_t problem_seed);
/// Bullet for everything (the `--checker bullet` configuration).
ExpertResult solveExpert(CollisionWorld& world, const Eigen::VectorXd& start,
                         const Eigen::VectorXd& goal, const ExpertSettings& settings,
                         uint64_t problem_seed);

}  // namespace fmp::expert
