// Beyond best-of-N: clearance guidance of the flow sampler (fmp-N+guide) and optimiser repair
// of the best goal-reaching candidates (fmp-N+opt).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "fmp/core/collision_world.h"
#include "fmp/core/path_metrics.h"
#include "fmp/evaluator/best_of_n.h"
#include "fmp/expert/optimizer.h"

namespace fmp::evaluator {

/// fmp-N+guide: after each of the last `steps` Euler steps of every policy call the chunk moves
/// along −weight · ∇ Σ hinge(safety − d(q)) (policy::SampleGuidance).
struct GuidanceSettings {
  int steps{3};          ///< k
  double weight{0.015};  ///< λ (rad² per m: a waypoint moves λ times its cost gradient per step)
  double safety_distance_m{
      0.03};  ///< δ of the guidance cost (above the best-of-N δ_safe, so it pushes clear)
  bool include_self{true};  ///< self pairs count too
  bool waypoint_space{
      true};  ///< descend in the waypoints (true) or the increments (policy::SampleGuidance)
};

/// C = Σ over the rows of `q` (configurations) and over the near pairs (robot–scene, and self
/// pairs when `include_self`) of hinge(safety − d), d the checker's signed distance of the pair.
/// With `grad`, ∂C/∂q (same shape as q) from the witness normals and point Jacobians:
/// ∂d/∂q = nᵀ J_link(p) − nᵀ J_other(p') — analytic, no autograd. On a ScreenedChecker the
/// sphere model gives the distances (smooth witnesses); on Bullet, its own.
double clearanceCost(CollisionChecker& checker, const Eigen::MatrixXd& q, double safety_m,
                     bool include_self, Eigen::MatrixXd* grad);

/// fmp-N+opt: when best-of-N finds no valid candidate, the `candidates` goal-reaching ones of
/// least cost are polished by the expert's optimiser within `budget_s` in total.
struct RepairSettings {
  int candidates{3};
  double budget_s{0.2};
};

struct RepairOutcome {
  bool repaired{false};
  JointPath path;      ///< the verified path when repaired
  int candidate{-1};   ///< index of the candidate it came from
  int tried{0};        ///< candidates handed to the optimiser
  int eligible{0};     ///< goal-reaching candidates
  double time_s{0.0};  ///< all of it: ranking, optimisation, verification
  std::string detail;  ///< why nothing was repaired, or the optimiser's status
};

/// Ranks the goal-reaching candidates by their exact best-of-N cost (`selection` δ and goal
/// test, on `screen`), then for the cheapest `settings.candidates`: the candidate up to its goal
/// waypoint, joined to `goal`, is the optimiser's seed (every clearance row held to d_safe, not
/// to the seed's value); the first result that passes the expert's dense Bullet verification
/// (`judge`, 0.01 rad, the step bound `max_step_rad`) is returned.
RepairOutcome repairCandidates(CollisionWorld& judge, CollisionChecker& screen,
                               const std::vector<JointPath>& candidates,
                               const Eigen::Isometry3d& goal_pose, const Eigen::VectorXd& goal,
                               const BestOfNSettings& selection, const RepairSettings& settings,
                               expert::OptimizerSettings optimizer, double max_step_rad);

}  // namespace fmp::evaluator
