// Ipopt trajectory optimisation over K waypoints with signed-distance constraints from a hot-loop checker.
#pragma once

#include <string>

#include "fmp/core/collision_checker.h"
#include "fmp/core/path_metrics.h"

namespace fmp::expert {

struct OptimizerSettings {
  int waypoints{64};                 ///< K, start and goal included (both fixed)
  double acceleration_weight{4.0};   ///< weight of Σ‖Δ²q‖² against Σ‖Δq‖²
  double safety_distance_m{0.01};    ///< d_safe: every link, every waypoint, scene and self
  double active_distance_m{0.06};    ///< (waypoint, link) pairs nearer than this get a constraint
  double max_step_rad{0.12};         ///< per-joint increment bound between waypoints
  int max_iterations{100};
  double tolerance{1e-4};
  double max_cpu_s{2.0};             ///< wall-clock time inside Ipopt (s), all rounds (waits for the MUMPS lock excluded)
  int active_set_rounds{3};          ///< re-solves after adding newly near pairs
};

enum class OptimizeStatus { Converged, Acceptable, IterationLimit, TimeLimit, Infeasible, Failed };

const char* optimizeStatusName(OptimizeStatus status);

struct OptimizeResult {
  OptimizeStatus status{OptimizeStatus::Failed};
  std::string ipopt_status;     ///< Ipopt's ApplicationReturnStatus, as text
  JointPath path;               ///< K waypoints (the best iterate when not converged)
  int iterations{0};            ///< summed over active-set rounds
  int rounds{0};
  int collision_constraints{0}; ///< in the last round
  double objective{0.0};
  double time_s{0.0};
  bool best_feasible{false};    ///< cut short, and `path` is the best feasible point evaluated
};

/// `count` waypoints along `path` that keep every vertex of it (steps shared out by segment
/// length, at least one per segment); with more vertices than that, a uniform resampling by arc
/// length. The optimiser's initial guess, so it does not cut the corners the shortcutter checked.
JointPath resampleKeepingVertices(const JointPath& path, int count);

/// Optimises `initial` (any number of waypoints; resampled to K keeping its vertices) in the world's scene:
/// minimise Σ‖q_{k+1} − q_k‖² + w Σ‖q_{k+1} − 2q_k + q_{k−1}‖² subject to joint limits,
/// |q_{k+1,j} − q_{k,j}| ≤ max_step and d(q_k, link) ≥ d_safe for the active (waypoint, link)
/// pairs, whose gradients are the witness normals times the link point Jacobians. The
/// objective's exact banded Hessian is given to Ipopt (constraint curvature is neglected).
OptimizeResult optimizeTrajectory(CollisionChecker& world, const JointPath& initial,
                                  const OptimizerSettings& settings);

}  // namespace fmp::expert
