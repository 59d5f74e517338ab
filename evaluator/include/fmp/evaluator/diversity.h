// Diversity of N sampled paths for one query (the paper's "Best-of-N Sampling" table).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "fmp/core/collision_world.h"
#include "fmp/evaluator/best_of_n.h"
#include "fmp/evaluator/metrics.h"

namespace fmp::evaluator {

struct DiversityResult {
  int candidates{0};
  /// Mean pairwise per-waypoint distance: for each pair of paths, the mean over their common
  /// waypoints of ‖q_t^i − q_t^j‖₂ (rad) / of the tip positions' distance (m); mean ± std over
  /// pairs.
  Summary joint_rad;
  Summary ee_m;
  int goal_reaching{0};   ///< candidates whose end effector reaches the goal at some waypoint
  int collision_free{0};  ///< candidates of cost 0 (δ_safe, waypoints up to the goal waypoint)
  int both{0};            ///< both: what best-of-N can return
};

/// Measures the candidate set in the world's current scene (costs as in best-of-N, all counted).
DiversityResult measureDiversity(CollisionWorld& world, const std::vector<JointPath>& candidates,
                                 const Eigen::Isometry3d& goal_pose,
                                 const BestOfNSettings& settings);

}  // namespace fmp::evaluator
