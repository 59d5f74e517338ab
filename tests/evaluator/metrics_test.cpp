// Metrics: goal error, validity, C/S/J on the dataset step, clearance, summaries.
#include "fmp/evaluator/metrics.h"

#include <gtest/gtest.h>

#include "fixtures.h"

namespace fmp::evaluator {
namespace {

using test::goal;
using test::line;
using test::start;
using test::tipPose;

TEST(MetricsTest, GoalErrorHasKnownPositionAndAngle) {
  Eigen::Isometry3d goal_pose = Eigen::Isometry3d::Identity();
  goal_pose.translation() = Eigen::Vector3d(0.3, 0.2, 0.1);
  Eigen::Isometry3d pose = goal_pose;
  pose.translation() += Eigen::Vector3d(0.03, 0.0, 0.04);
  pose.rotate(Eigen::AngleAxisd(30.0 * kDegree, Eigen::Vector3d::UnitX()));
  const GoalError e = goalError(pose, goal_pose);
  EXPECT_NEAR(e.position_m, 0.05, 1e-12);
  EXPECT_NEAR(e.angle_rad, 30.0 * kDegree, 1e-9);
  EXPECT_TRUE(e.within({0.05, 31 * kDegree}));
  EXPECT_FALSE(e.within({0.049, 31 * kDegree}));
  EXPECT_FALSE(e.within({0.05, 29 * kDegree}));
}

TEST(MetricsTest, StraightFreePathHasItsLengthNoSmoothnessCostAndReachesTheGoal) {
  CollisionWorld world(test::ur5e());
  MetricSettings s;
  const Eigen::VectorXd a = start(), b = goal();
  const PathMetrics m = measurePath(world, {a, b}, tipPose(b), s);
  EXPECT_TRUE(m.success());
  EXPECT_TRUE(m.successStrict());
  EXPECT_NEAR(m.length_rad, (b - a).norm(), 1e-9);
  // 2.4 rad on joint 0 at 0.12 rad per step: 20 equal steps, 21 waypoints, no curvature.
  EXPECT_TRUE(m.waypoints == 21 || m.waypoints == 22)
      << m.waypoints;  // 2.4 / 0.12 rounds either way
  EXPECT_NEAR(m.smoothness, 0.0, 1e-12);
  EXPECT_NEAR(m.jerk, 0.0, 1e-12);
  EXPECT_NEAR(m.min_clearance_m, s.clearance_cap_m, 1e-12);  // nothing in the scene
}

TEST(MetricsTest, CornerPathHasKnownSmoothnessOnTheDatasetStep) {
  CollisionWorld world(test::ur5e());
  MetricSettings s;
  s.max_step_rad = 0.1;
  const Eigen::VectorXd a = start();
  Eigen::VectorXd b = a, c = a;
  b[0] += 0.2;
  c[0] += 0.2;
  c[5] += 0.2;  // a right-angle corner, 2 steps each way after interpolation
  const PathMetrics m = measurePath(world, {a, b, c}, tipPose(c), s);
  EXPECT_EQ(m.waypoints, 5);
  EXPECT_NEAR(m.length_rad, 0.4, 1e-12);
  // Second differences: 0, (−0.1, +0.1) at the corner, 0 → mean of 3 = 0.1·√2 / 3.
  EXPECT_NEAR(m.smoothness, 0.1 * std::sqrt(2.0) / 3.0, 1e-12);
  // Third differences over 2 windows, each of norm 0.1·√2.
  EXPECT_NEAR(m.jerk, 0.1 * std::sqrt(2.0), 1e-12);
}

TEST(MetricsTest, GoalToleranceSeparatesTheTwoSuccessCriteria) {
  CollisionWorld world(test::ur5e());
  MetricSettings s;
  Eigen::Isometry3d off = tipPose(goal());
  off.translation() += Eigen::Vector3d(0.0, 0.03, 0.0);
  PathMetrics m = measurePath(world, {start(), goal()}, off, s);
  EXPECT_TRUE(m.success());
  EXPECT_FALSE(m.successStrict());
  off.translation() += Eigen::Vector3d(0.0, 0.03, 0.0);
  m = measurePath(world, {start(), goal()}, off, s);
  EXPECT_FALSE(m.reaches_goal);
  EXPECT_FALSE(m.success());
  EXPECT_NEAR(m.goal_error.position_m, 0.06, 1e-9);
}

TEST(MetricsTest, CollisionAndLimitViolationsAreFound) {
  CollisionWorld world(test::ur5e());
  world.setObstacles(test::wallScene());
  MetricSettings s;
  // Waypoints alone are free; the segment between them crosses the wall.
  PathMetrics m = measurePath(world, {start(), goal()}, tipPose(goal()), s);
  EXPECT_FALSE(m.collision_free);
  EXPECT_NE(m.failure.find("segment 0-1"), std::string::npos) << m.failure;
  EXPECT_LT(m.min_clearance_m, 0.0);
  Eigen::VectorXd out = goal();
  out[1] = 7.0;  // beyond the ±2π limit
  m = measurePath(world, {start(), out}, tipPose(goal()), s);
  EXPECT_FALSE(m.within_limits);
  EXPECT_NE(m.failure.find("joint 1 outside its limits at waypoint 1"), std::string::npos)
      << m.failure;
}

TEST(MetricsTest, SummaryIsMeanAndPopulationStd) {
  const Summary s = summarize({1, 2, 3, 4});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, std::sqrt(1.25), 1e-12);
  EXPECT_EQ(summarize({}).n, 0);
  EXPECT_STREQ(taskStatusName(TaskStatus::GoalMissed), "goal_missed");
  EXPECT_STREQ(taskStatusName(TaskStatus::NoPath), "no_path");
}

}  // namespace
}  // namespace fmp::evaluator

namespace fmp::evaluator {
namespace {

/// A thin vertical post `offset` radially outward (in the base's xy plane) from the tool at q.
std::vector<Obstacle> postAt(const Eigen::VectorXd& q, double offset) {
  const Eigen::Vector3d tip = test::tipPose(q).translation();
  const Eigen::Vector3d out = Eigen::Vector3d(tip.x(), tip.y(), 0).normalized();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = tip + offset * out;
  return {{"post", Box{Eigen::Vector3d(0.005, 0.005, 0.3)}, pose}};
}

TEST(MetricsTest, ClearanceIsTheLeastOverTheCheckedConfigurationsNotTheMetricSteps) {
  // Two waypoints 1.2 rad of shoulder pan apart: the metric steps are 0.12 rad, the collision
  // check's 0.01 rad. The post stands beside the tool at pan +0.06 rad from the start,
  // halfway between two metric steps.
  const Eigen::VectorXd a = test::start();
  Eigen::VectorXd b = a, mid = a;
  b[0] += 1.2;
  mid[0] += 0.06;
  CollisionWorld world(test::ur5e());
  world.setObstacles(postAt(mid, 0.08));
  MetricSettings s;
  const PathMetrics m = measurePath(world, {a, b}, test::tipPose(b), s);
  // Brute force at 0.001 rad: the true closest approach.
  double truth = 1.0, metric_steps = 1.0;
  for (int i = 0; i <= 1200; ++i) {
    Eigen::VectorXd q = a;
    q[0] += 0.001 * i;
    truth = std::min(truth, world.sceneDistance(q, 0.1).distance_m);
  }
  for (const Eigen::VectorXd& q : interpolateToMaxStep({a, b}, s.max_step_rad)) {
    metric_steps = std::min(metric_steps, world.sceneDistance(q, 0.1).distance_m);
  }
  ASSERT_GT(truth, 0.0);
  EXPECT_GT(metric_steps, truth + 0.005);  // what the metric steps would have said (optimistic)
  // Within what the tool can travel in half a 0.01 rad step (~0.6 m lever: 3 mm).
  EXPECT_GE(m.min_clearance_m, truth - 1e-9);
  EXPECT_LE(m.min_clearance_m, truth + 0.003);
}

TEST(MetricsTest, SelfClearanceAndPathSanityHaveKnownValues) {
  CollisionWorld world(test::ur5e());
  MetricSettings s;
  const Eigen::VectorXd q = test::start();
  // One configuration held: the self clearance is Bullet's self distance there.
  const PathMetrics held = measurePath(world, {q, q}, test::tipPose(q), s);
  EXPECT_NEAR(held.min_self_clearance_m,
              std::min(s.clearance_cap_m, world.selfDistance(q, s.clearance_cap_m).distance_m),
              1e-12);
  // Steps 0.1 (joint 1), then 0.3 (joint 2) and 0.05 (joint 0): the largest is 0.3.
  Eigen::VectorXd q1 = q, q2 = q;
  q1[1] += 0.1;
  q2 = q1;
  q2[2] += 0.3;
  q2[0] += 0.05;
  Eigen::VectorXd goal = q2;
  goal[5] += 0.4;  // 0.4 rad from the goal configuration, in joint space
  const PathMetrics m = measurePath(world, {q, q1, q2}, test::tipPose(q2), s, &goal);
  EXPECT_NEAR(m.max_step_rad, 0.3, 1e-12);
  EXPECT_EQ(m.path_waypoints, 3);
  EXPECT_NEAR(m.goal_joint_distance_rad, 0.4, 1e-12);
  EXPECT_TRUE(
      std::isnan(measurePath(world, {q, q1}, test::tipPose(q1), s).goal_joint_distance_rad));
}

}  // namespace
}  // namespace fmp::evaluator
