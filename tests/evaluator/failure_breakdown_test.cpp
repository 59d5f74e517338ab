// The failure breakdown: a hand-made scene whose first collision is known (which waypoint or
// segment, which body, which obstacle, how far along), and the path distance to the expert's.
#include <gtest/gtest.h>

#include "failure_report.h"
#include "fixtures.h"
#include "fmp/evaluator/metrics.h"

namespace fmp::evaluator {
namespace {

using test::q6;

/// A 4 cm cube centred on the tool's origin at configuration q: the tool's own body touches it,
/// and on a path that turns the base 0.3 rad a step (the tool moves ~15 cm), no other waypoint.
std::vector<Obstacle> cubeAtTool(const Eigen::VectorXd& q) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = test::tipPose(q).translation();
  return {{"probe_cube", Box{Eigen::Vector3d::Constant(0.04)}, pose}};
}

JointPath basePath(double step, int steps) {
  JointPath p;
  for (int i = 0; i <= steps; ++i) p.push_back(q6(-1.5 + step * i, -1.2, 1.6, -1.9, -1.57, 0));
  return p;
}

TEST(FailureBreakdown, TheFirstContactIsTheKnownWaypointBodyAndObstacle) {
  CollisionWorld world(fmp::test::ur5e());
  const JointPath path = basePath(0.3, 10);  // 11 waypoints
  world.setObstacles(cubeAtTool(path[6]));
  const PathMetrics m = measurePath(world, path, test::tipPose(path.back()), MetricSettings{});
  ASSERT_FALSE(m.collision_free);
  const FirstContact& c = m.first_contact;
  ASSERT_TRUE(c.found);
  EXPECT_EQ(c.waypoint, 6);
  EXPECT_FALSE(c.on_segment);
  EXPECT_NEAR(c.fraction, 0.6, 1e-12);
  EXPECT_FALSE(c.self);
  EXPECT_EQ(c.other, "probe_cube");
  EXPECT_EQ(c.link, "wrist_3_link");  // the body that carries the tool frame
  EXPECT_GT(c.depth_m, 0.005);        // the cube's centre is inside the body
  EXPECT_EQ(m.failure, "scene or self collision at waypoint 6");
}

TEST(FailureBreakdown, ASegmentContactIsPlacedBetweenItsWaypoints) {
  CollisionWorld world(fmp::test::ur5e());
  const JointPath path = basePath(0.3, 10);
  // The cube where the tool is half way from waypoint 3 to 4: both waypoints are ~7 cm clear.
  world.setObstacles(cubeAtTool(0.5 * (path[3] + path[4])));
  const PathMetrics m = measurePath(world, path, test::tipPose(path.back()), MetricSettings{});
  ASSERT_TRUE(m.first_contact.found);
  EXPECT_TRUE(m.first_contact.on_segment);
  EXPECT_EQ(m.first_contact.waypoint, 3);
  EXPECT_GT(m.first_contact.fraction, 0.3);
  EXPECT_LT(m.first_contact.fraction, 0.35);  // the first colliding sample, before the middle
  EXPECT_EQ(m.first_contact.other, "probe_cube");
  EXPECT_EQ(m.failure, "scene or self collision on segment 3-4");
}

TEST(FailureBreakdown, TheJudgedCheckFindsWhatMeasurePathFindsAtItsStepOnly) {
  // firstJudgedCollision is measurePath's collision rule, and what the OMPL planners check their
  // returned path with: the same hit, and a step coarser than the segment misses the cube the
  // judge's step finds (why a planner checking other points than the judge could return a path
  // the judge calls a collision).
  CollisionWorld world(fmp::test::ur5e());
  const JointPath path = basePath(0.3, 10);
  world.setObstacles(cubeAtTool(0.5 * (path[3] + path[4])));
  const JudgedHit hit = firstJudgedCollision(world, path, MetricSettings{}.resolution_rad);
  ASSERT_TRUE(hit.found);
  EXPECT_TRUE(hit.on_segment);
  EXPECT_EQ(hit.waypoint, 3);
  ASSERT_EQ(hit.q.size(), 6);
  EXPECT_TRUE(world.inCollision(hit.q));
  const PathMetrics m = measurePath(world, path, test::tipPose(path.back()), MetricSettings{});
  EXPECT_NEAR(hit.fraction, m.first_contact.fraction, 1e-12);
  EXPECT_FALSE(firstJudgedCollision(world, path, 1.0).found);  // one sample per segment: its end
  world.setObstacles(cubeAtTool(path[6]));
  const JudgedHit at = firstJudgedCollision(world, path, 0.01);
  ASSERT_TRUE(at.found);
  EXPECT_FALSE(at.on_segment);
  EXPECT_EQ(at.waypoint, 6);
  world.setObstacles({});
  EXPECT_FALSE(firstJudgedCollision(world, path, 0.01).found);
}

TEST(FailureBreakdown, AFreePathHasNoContact) {
  CollisionWorld world(fmp::test::ur5e());
  const PathMetrics m = measurePath(world, basePath(0.3, 10),
                                    test::tipPose(basePath(0.3, 10).back()), MetricSettings{});
  EXPECT_TRUE(m.collision_free);
  EXPECT_FALSE(m.first_contact.found);
}

TEST(FailureBreakdown, PathDistanceIsTheMeanJointGapAfterResampling) {
  Eigen::MatrixXd a(3, 2), b(5, 2);
  a << 0, 0, 0.5, 0, 1, 0;
  b << 0, 0.1, 0.25, 0.1, 0.5, 0.1, 0.75, 0.1, 1, 0.1;  // the same line, 0.1 rad apart
  EXPECT_NEAR(meanPathDistance(a, b), 0.1, 1e-12);
  EXPECT_NEAR(meanPathDistance(a, a), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(meanPathDistance(a, Eigen::MatrixXd(0, 2))));
}

}  // namespace
}  // namespace fmp::evaluator
