// Ipopt trajectory optimisation over K waypoints with signed-distance constraints from a hot-loop
// checker.
#pragma once

#include <string>

#include "fmp/core/collision_checker.h"
#include "fmp/core/path_metrics.h"

namespace fmp::expert {

struct OptimizerSettings {
  /// K at most, start and goal included (both fixed). The expert raises it for a seed whose
  /// travel needs more to meet the step bound, when no other seed gave a path (ExpertSettings).
  int waypoints{128};
  /// K from the seed: its largest joint's travel over this spacing, plus one, within
  /// [min_waypoints, waypoints] (0 = always `waypoints`). Below the step bound, so the
  /// optimiser has room to bend the path.
  double waypoint_spacing_rad{0.08};
  int min_waypoints{8};
  double acceleration_weight{4.0};  ///< weight of Σ‖Δ²q‖² against Σ‖Δq‖²
  double safety_distance_m{
      0.01};  ///< d_safe: every moving body along every segment, scene and self
  /// Distances are resolved up to d_safe + this; a farther (segment, body) row is inactive.
  double active_distance_m{0.06};
  double max_step_rad{kDefaultMaxStepRad};  ///< per-joint increment bound between waypoints
  /// Each free waypoint stays within this of the initial guess, per joint (0 = joint limits only).
  double corridor_rad{0.3};
  /// Clearance rows sample each segment at this per-joint step (the verifier's), ends included.
  double check_resolution_rad{0.01};
  /// τ of a row's soft minimum over its sub-samples and pairs (m): smooth for Ipopt, never
  /// above the least distance, at most τ·ln(terms) below it.
  double softmin_m{0.003};
  /// A clearance row the initial guess already has below d_safe (the sphere model is more
  /// pessimistic than the judge that passed the seed) is bounded by its initial value instead:
  /// it may not get worse. false: d_safe for every row (the NLP may then be infeasible).
  bool keep_initial_clearance{true};
  int max_iterations{100};
  /// Ipopt stops at the first of this many consecutive iterates within its acceptable
  /// tolerances (optimality 1e-2, constraint violation 1e-4: what the verifier holds). Measured
  /// on 30 shelf_wide + 30 tabletop_clutter problems: 5 (Ipopt's usual) took 28.8 / 20.6
  /// iterations, 1 takes 14.1 / 12.5 and halves the time inside Ipopt; every path still verifies,
  /// length and jerk are unchanged, smoothness S is up to 30 % higher (0.0023, bound 0.01).
  int acceptable_iterations{1};
  double tolerance{1e-4};
  /// Ipopt also stops when it stalls: once it has evaluated a feasible point better than the
  /// initial guess whose objective is within `stall_gap` (relative) of the least objective of
  /// its last `stall_window` iterates, feasible or not, that point is the result. On the shelf
  /// and cubby problems the swept rows' kinks keep the primal violation at 1e-3 for 100
  /// iterations while the objective no longer moves (0 = never; see
  /// docs/results/expert-v2/README.md, fourth slice).
  int stall_window{10};
  double stall_gap{0.02};
  double max_cpu_s{2.0};  ///< wall-clock time inside Ipopt (s) (waits for the MUMPS lock excluded)
};

enum class OptimizeStatus {
  Converged,
  Acceptable,
  IterationLimit,
  TimeLimit,
  Stalled,
  Infeasible,
  Failed
};

const char* optimizeStatusName(OptimizeStatus status);

struct OptimizeResult {
  OptimizeStatus status{OptimizeStatus::Failed};
  std::string ipopt_status;  ///< Ipopt's ApplicationReturnStatus, as text
  JointPath path;            ///< K waypoints (the best iterate when not converged)
  int waypoints{0};          ///< K chosen for this seed
  int iterations{0};
  int evaluations{0};         ///< clearance-row evaluations (new iterates and trial points)
  int64_t configurations{0};  ///< sub-samples that needed witnesses, over all evaluations
  int clearance_rows{0};      ///< (segment, moving body) rows
  double initial_min_clearance_m{0.0};  ///< least row value of the initial guess (capped)
  int initial_violations{
      0};  ///< rows of the initial guess below d_safe (their bound is their value)
  double objective{0.0};
  double time_s{0.0};
  bool best_feasible{false};  ///< cut short, and `path` is the best feasible point evaluated
};

/// `count` waypoints along `path` that keep every vertex of it (steps shared out by segment
/// length — its largest joint's travel, what the step bound measures — at least one per segment);
/// with more vertices than that, a uniform resampling by arc length. The optimiser's initial guess,
/// so it does not cut the corners the shortcutter checked.
JointPath resampleKeepingVertices(const JointPath& path, int count);

/// K for a seed path under `settings` (see OptimizerSettings::waypoint_spacing_rad).
int waypointCount(const JointPath& path, const OptimizerSettings& settings);

/// The least K at which resampleKeepingVertices(path, K) meets |q_{k+1,j} − q_{k,j}| ≤
/// max_step_rad (at most 16 × `waypoints`, for untrusted input; 2 for a path without travel).
/// Above `waypoints`, a capped K makes the initial guess break the step bound: Ipopt may then
/// report the NLP infeasible, and the seed fallback cannot meet the bound either.
int stepBoundCount(const JointPath& path, double max_step_rad, int waypoints);

/// Optimises `initial` (any number of waypoints; resampled to K keeping its vertices) in the
/// world's scene: minimise Σ‖q_{k+1} − q_k‖² + w Σ‖q_{k+1} − 2q_k + q_{k−1}‖² subject to joint
/// limits, |q_{k+1,j} − q_{k,j}| ≤ max_step, and for every segment and moving body, its least
/// distance (scene and self) over the segment sampled at check_resolution ≥ d_safe. The rows are
/// re-evaluated at every iterate (nothing frozen) from the sphere model when `world` is a
/// ScreenedChecker, else from `world`; gradients are witness normals times point Jacobians. A
/// row the initial guess already violates may not get worse. The objective's exact banded
/// Hessian is given to Ipopt (constraint curvature is neglected).
OptimizeResult optimizeTrajectory(CollisionChecker& world, const JointPath& initial,
                                  const OptimizerSettings& settings);

}  // namespace fmp::expert
