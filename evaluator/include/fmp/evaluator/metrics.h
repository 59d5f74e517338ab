// Per-task metrics (ARCHITECTURE.md): goal reaching, validity, C, S, J, clearance; mean ± std.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "fmp/core/collision_world.h"
#include "fmp/core/path_metrics.h"

namespace fmp::evaluator {

constexpr double kDegree = 0.017453292519943295;

/// A goal region around a goal end-effector pose.
struct GoalTolerance {
  double position_m{0.05};           ///< tip position error bound, m
  double angle_rad{15.0 * kDegree};  ///< tip orientation error bound (rotation angle), rad
};

/// Error of an end-effector pose against a goal pose (both `base_T_tip`).
struct GoalError {
  double position_m{0.0};
  double angle_rad{0.0};  ///< angle of goal⁻¹·pose, in [0, π]
  bool within(const GoalTolerance& tolerance) const {
    return position_m <= tolerance.position_m && angle_rad <= tolerance.angle_rad;
  }
};

GoalError goalError(const Eigen::Isometry3d& base_T_tip, const Eigen::Isometry3d& base_T_goal);

/// How paths are measured; stored with every eval run.
struct MetricSettings {
  GoalTolerance goal{0.05, 15.0 * kDegree};         ///< SR criterion
  GoalTolerance strict_goal{0.01, 15.0 * kDegree};  ///< strict SR variant
  /// The dataset's per-joint step (rad): every path is interpolated to it before C, S, J and
  /// the clearance are computed, so all planners are compared on one step scale.
  double max_step_rad{kDefaultMaxStepRad};
  double resolution_rad{0.01};  ///< per-joint step of the segment collision check between waypoints
  double clearance_cap_m{0.1};  ///< clearances are exact up to this distance
  double limit_tolerance{
      kJointLimitTolerance};  ///< joint limits may be exceeded by this much (rad or m)
};

/// Everything measured on one returned path.
/// Where a path first collides (the failure breakdown: which body, where along the path, how deep).
struct FirstContact {
  bool found{false};
  int waypoint{-1};        ///< the colliding waypoint, or the start of the colliding segment
  bool on_segment{false};  ///< between waypoints `waypoint` and `waypoint` + 1
  double fraction{0.0};    ///< position along the path, 0 (start) to 1 (last waypoint)
  bool self{false};        ///< robot–robot rather than robot–scene
  std::string link;        ///< the robot body of the deepest pair ("" when Bullet names none)
  std::string other;       ///< the obstacle's name, or the other body for a self contact
  double depth_m{0.0};     ///< penetration depth of the deepest pair (m, >= 0)
};

struct PathMetrics {
  bool within_limits{false};
  bool collision_free{false};  ///< no scene or self contact at any waypoint or on any segment
  std::string failure;  ///< first violation found ("" when valid), e.g. "scene or self collision at
                        ///< waypoint 12"
  FirstContact first_contact;  ///< the first collision's details (found when one is)
  GoalError goal_error;        ///< of the final waypoint
  bool reaches_goal{false};    ///< within MetricSettings::goal
  bool reaches_goal_strict{false};
  double length_rad{0.0}, smoothness{0.0}, jerk{0.0};  ///< on the interpolated path
  int waypoints{0};                                    ///< of the interpolated path
  /// Least robot–scene and robot–self signed distances (capped at MetricSettings::clearance_cap_m)
  /// over exactly the configurations the collision check visits: every waypoint and every
  /// segment sample at MetricSettings::resolution_rad. NaN when the path leaves the joint limits.
  double min_clearance_m{0.0};
  double min_self_clearance_m{0.0};
  /// Path sanity, of the path as the planner returned it (before interpolation).
  double max_step_rad{0.0};  ///< largest per-joint change between consecutive waypoints
  int path_waypoints{0};     ///< waypoints
  double goal_joint_distance_rad{
      0.0};  ///< ‖q_last − q_goal‖₂ (NaN when no goal configuration is given)

  bool success() const { return within_limits && collision_free && reaches_goal; }
  bool successStrict() const { return success() && reaches_goal_strict; }
};

/// Measures `path` in the world's current scene against the goal pose. Throws fmp::Error for an
/// empty path or wrong-sized waypoints.
PathMetrics measurePath(CollisionWorld& world, const JointPath& path,
                        const Eigen::Isometry3d& goal_pose, const MetricSettings& settings,
                        const Eigen::VectorXd* goal_q = nullptr);

/// Where the judge first finds `path` in collision: every waypoint in order, then every segment
/// at `resolution_rad` (segmentFree's samples, `segmentPoint(a, b, i, n)`), the rule
/// measurePath's `collision_free` follows. `found` false: the judge calls the path free.
struct JudgedHit {
  bool found{false};
  int waypoint{-1};  ///< the colliding waypoint, or the first of the colliding segment
  bool on_segment{false};
  Eigen::VectorXd q;     ///< the colliding configuration (empty: a segment no sample of locates)
  double fraction{0.0};  ///< position along the path, 0 (start) to 1 (last waypoint)
};
JudgedHit firstJudgedCollision(CollisionChecker& world, const JointPath& path,
                               double resolution_rad);

/// Outcome of one task, as stored in eval_results.status.
enum class TaskStatus { Success, NoPath, Collision, GoalMissed, Timeout, Error };

/// "success", "no_path", "collision", "goal_missed", "timeout", "error".
const char* taskStatusName(TaskStatus status);

/// Mean and population standard deviation (numpy's default) of a sample.
struct Summary {
  int n{0};
  double mean{0.0};
  double std{0.0};
};
Summary summarize(const std::vector<double>& values);

}  // namespace fmp::evaluator
