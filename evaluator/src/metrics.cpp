// Path measurement for the evaluator: limits, dense collision checks, goal error, C/S/J, clearance.
#include "fmp/evaluator/metrics.h"

#include <algorithm>
#include <cmath>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"

namespace fmp::evaluator {

GoalError goalError(const Eigen::Isometry3d& base_T_tip, const Eigen::Isometry3d& base_T_goal) {
  GoalError e;
  e.position_m = (base_T_tip.translation() - base_T_goal.translation()).norm();
  const Eigen::Matrix3d r = base_T_goal.linear().transpose() * base_T_tip.linear();
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  e.angle_rad = std::acos(c);
  return e;
}

const char* taskStatusName(TaskStatus status) {
  switch (status) {
    case TaskStatus::Success:
      return "success";
    case TaskStatus::NoPath:
      return "no_path";
    case TaskStatus::Collision:
      return "collision";
    case TaskStatus::GoalMissed:
      return "goal_missed";
    case TaskStatus::Timeout:
      return "timeout";
    case TaskStatus::Error:
      return "error";
  }
  return "error";
}

namespace {

/// The deepest contact at a colliding configuration, placed at `fraction` of the path.
FirstContact contactAt(CollisionWorld& world, const Eigen::VectorXd& q, int waypoint,
                       bool on_segment, double fraction) {
  FirstContact c;
  c.found = true;
  c.waypoint = waypoint;
  c.on_segment = on_segment;
  c.fraction = fraction;
  const RobotModel& robot = world.robot();
  const std::vector<Proximity> pairs = world.nearPairs(q, 1e-6, true);
  const Proximity* deepest = nullptr;
  for (const Proximity& p : pairs)
    if (!deepest || p.distance_m < deepest->distance_m) deepest = &p;
  if (!deepest) return c;
  c.link = robot.links()[static_cast<size_t>(deepest->link)].name;
  c.self = deepest->obstacle < 0;
  if (c.self)
    c.other = robot.links()[static_cast<size_t>(deepest->other_link)].name;
  else if (deepest->obstacle < world.obstacleCount())
    c.other = world.obstacle(deepest->obstacle).name;
  else
    c.other = "a held body";
  c.depth_m = std::max(0.0, -deepest->distance_m);
  return c;
}

}  // namespace

JudgedHit firstJudgedCollision(CollisionChecker& world, const JointPath& path,
                               double resolution_rad) {
  JudgedHit hit;
  const double last = std::max<double>(1.0, static_cast<double>(path.size() - 1));
  for (size_t t = 0; t < path.size(); ++t) {
    if (!world.inCollision(path[t])) continue;
    return {true, static_cast<int>(t), false, path[t], static_cast<double>(t) / last};
  }
  for (size_t t = 1; t < path.size(); ++t) {
    if (world.segmentFree(path[t - 1], path[t], resolution_rad)) continue;
    // The first colliding sample in path order (segmentFree checks coarse to fine).
    const int n = segmentSteps(path[t - 1], path[t], resolution_rad);
    for (int i = 1; i <= n; ++i) {
      const Eigen::VectorXd q = segmentPoint(path[t - 1], path[t], i, n);
      if (!world.inCollision(q)) continue;
      return {true, static_cast<int>(t - 1), true, q,
              (static_cast<double>(t - 1) + static_cast<double>(i) / n) / last};
    }
    // The segment check failed but no sample of it alone collides: a collision all the same,
    // located at the segment, without a configuration.
    return {true, static_cast<int>(t - 1), true, Eigen::VectorXd(),
            static_cast<double>(t - 1) / last};
  }
  return hit;
}

PathMetrics measurePath(CollisionWorld& world, const JointPath& path,
                        const Eigen::Isometry3d& goal_pose, const MetricSettings& settings,
                        const Eigen::VectorXd* goal_q) {
  const RobotModel& robot = world.robot();
  if (path.empty()) throw Error("measurePath: empty path");
  for (size_t t = 0; t < path.size(); ++t) {
    if (path[t].size() != robot.dof()) {
      throw Error("measurePath: waypoint " + std::to_string(t) + " has " +
                  std::to_string(path[t].size()) + " joints, robot " + robot.name() + " has " +
                  std::to_string(robot.dof()));
    }
  }
  PathMetrics m;
  m.path_waypoints = static_cast<int>(path.size());
  m.max_step_rad = maxStep(path);
  m.goal_joint_distance_rad =
      goal_q && goal_q->size() == robot.dof() ? (path.back() - *goal_q).norm() : std::nan("");
  const JointPath dense = interpolateToMaxStep(path, settings.max_step_rad);
  m.waypoints = static_cast<int>(dense.size());
  m.length_rad = pathLength(dense);
  m.smoothness = pathSmoothness(dense);
  m.jerk = pathJerk(dense);

  KinematicsData kin(robot);
  forwardKinematicsUnchecked(robot, kin, path.back());
  m.goal_error = goalError(endEffectorPose(robot, kin), goal_pose);
  m.reaches_goal = m.goal_error.within(settings.goal);
  m.reaches_goal_strict = m.goal_error.within(settings.strict_goal);

  m.within_limits = true;
  for (size_t t = 0; t < path.size() && m.within_limits; ++t) {
    if (const int j = robot.jointOutsideLimits(path[t], settings.limit_tolerance); j >= 0) {
      m.within_limits = false;
      m.failure =
          "joint " + std::to_string(j) + " outside its limits at waypoint " + std::to_string(t);
    }
  }
  if (!m.within_limits) {
    m.min_clearance_m = m.min_self_clearance_m = std::nan("");
    return m;  // the collision world refuses configurations outside the limits
  }
  const JudgedHit hit = firstJudgedCollision(world, path, settings.resolution_rad);
  m.collision_free = !hit.found;
  if (hit.found) {
    m.failure = hit.on_segment
                    ? "scene or self collision on segment " + std::to_string(hit.waypoint) + "-" +
                          std::to_string(hit.waypoint + 1)
                    : "scene or self collision at waypoint " + std::to_string(hit.waypoint);
    if (hit.q.size() > 0)
      m.first_contact = contactAt(world, hit.q, hit.waypoint, hit.on_segment, hit.fraction);
  }
  // Clearance at the configurations the collision check visits (not the coarser metric steps).
  m.min_clearance_m = m.min_self_clearance_m = settings.clearance_cap_m;
  auto visit = [&](const Eigen::VectorXd& q) {
    m.min_clearance_m =
        std::min(m.min_clearance_m, world.sceneDistance(q, settings.clearance_cap_m).distance_m);
    m.min_self_clearance_m = std::min(m.min_self_clearance_m,
                                      world.selfDistance(q, settings.clearance_cap_m).distance_m);
  };
  visit(path.front());
  for (size_t t = 1; t < path.size(); ++t) {
    const int n = segmentSteps(path[t - 1], path[t], settings.resolution_rad);
    for (int i = 1; i <= n; ++i) visit(segmentPoint(path[t - 1], path[t], i, n));
  }
  return m;
}

Summary summarize(const std::vector<double>& values) {
  Summary s;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / s.n;
  double sq = 0;
  for (double v : values) sq += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sq / s.n);
  return s;
}

}  // namespace fmp::evaluator
