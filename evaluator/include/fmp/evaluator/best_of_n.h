// Best-of-N candidate selection (paper Alg. 3) with the Bullet collision world.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "fmp/core/collision_world.h"
#include "fmp/core/deadline.h"
#include "fmp/core/path_metrics.h"
#include "fmp/evaluator/metrics.h"

namespace fmp::evaluator {

enum class Selection {
  FirstValid,  ///< Alg. 3: the first candidate, in sampling order, that reaches the goal with cost
               ///< 0
  MinCost,  ///< Eq. 8: the goal-reaching candidate of least cost (all costs counted, no early exit)
};

/// "first-valid" or "min-cost".
const char* selectionName(Selection selection);
/// Parses "first-valid" / "min-cost"; throws fmp::Error naming the value otherwise.
Selection parseSelection(const std::string& name);

struct BestOfNSettings {
  /// δ_safe (m): a waypoint costs 1 when its minimum robot–scene signed distance is below it.
  double safety_distance_m{0.01};
  Selection selection{Selection::FirstValid};
  /// ReachedGoal (paper Alg. 2): a candidate reaches the goal at the first waypoint whose
  /// end-effector pose is within this tolerance of the goal pose; it is truncated there.
  GoalTolerance goal{0.05, 15.0 * kDegree};
  bool include_self{true};  ///< a waypoint in self collision also costs 1
};

/// What the selector learned about one candidate.
struct CandidateCheck {
  int goal_waypoint{-1};  ///< first waypoint (>= 1) that reaches the goal; -1 when none does
  /// Cost C over waypoints 1..goal_waypoint (or the whole path when it misses the goal); with
  /// FirstValid it stops at the first costly waypoint, so it is then 1 (a lower bound).
  /// -1 when the candidate was never collision-checked.
  int cost{-1};
  bool cost_exact{false};
  int configurations_checked{0};  ///< waypoints whose distance was queried
};

struct BestOfNResult {
  int chosen{-1};                     ///< index of the returned candidate; -1 only for an empty set
  bool satisfied{false};              ///< the returned candidate reaches the goal with cost 0
  JointPath path;                     ///< the returned candidate, truncated at its goal waypoint
  int candidates_checked{0};          ///< candidates examined before the choice (incl. the chosen)
  int64_t configurations_checked{0};  ///< distance queries over all candidates
  double check_s{0.0};                ///< wall-clock time of the selection
  std::vector<CandidateCheck> checks;  ///< one per candidate examined
  /// The deadline passed before every candidate was examined: the choice is among `checks`
  /// (chosen is -1 and the path empty when none was).
  bool stopped_at_deadline{false};
};

/// Selects among `candidates` (each a path starting at the start configuration) in the world's
/// current scene. Waypoints outside the joint limits count as costly without a distance query.
/// When no candidate satisfies the rule, the first goal-reaching candidate with the least known
/// cost is returned (else candidate 0), so the evaluator can say why the task failed.
/// `world` is the hot-loop checker: Bullet, or the sphere screen whose flags Bullet confirms
/// (the same costs, at the sphere model's speed for free waypoints). `deadline` is looked at
/// before each candidate.
BestOfNResult selectBestOfN(CollisionChecker& world, const std::vector<JointPath>& candidates,
                            const Eigen::Isometry3d& goal_pose, const BestOfNSettings& settings,
                            const Deadline& deadline = Deadline());

/// Best-of-N's joint-limit rule: every joint finite and within its limits (1e-9 of slack).
bool withinLimits(const RobotModel& robot, const Eigen::VectorXd& q);

/// The first waypoint index t >= 1 whose end-effector pose is within `tolerance` of the goal,
/// or -1.
int firstGoalWaypoint(const RobotModel& robot, KinematicsData& kin, const JointPath& path,
                      const Eigen::Isometry3d& goal_pose, const GoalTolerance& tolerance);

}  // namespace fmp::evaluator
