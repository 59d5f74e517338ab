// The self-collision sampling pass: determinism, adjacency, and consistency with the world.
#include "fmp/core/self_collision.h"

#include <gtest/gtest.h>

#include "fmp/core/collision_world.h"
#include "test_paths.h"

namespace fmp {
namespace {

TEST(SelfCollision, Ur5ePairsAreDeterministicAndConsistent) {
  RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  SelfCollisionSettings settings;
  settings.samples = 3000;
  settings.seed = 5;
  const SelfCollisionReport a = computeDisabledPairs(robot, settings);
  const SelfCollisionReport b = computeDisabledPairs(robot, settings);
  ASSERT_EQ(a.disabled.size(), b.disabled.size());
  for (size_t i = 0; i < a.disabled.size(); ++i) {
    EXPECT_EQ(a.disabled[i].link_a, b.disabled[i].link_a);
    EXPECT_EQ(a.disabled[i].link_b, b.disabled[i].link_b);
  }
  EXPECT_EQ(a.adjacent.size(), 6u);  // one per revolute joint
  EXPECT_GT(a.enabled_pairs, 0);
  // The pair that collides when the arm folds must stay enabled.
  robot.setDisabledPairs(a.disabled);
  CollisionWorld world(robot);
  Eigen::VectorXd q(6);
  q << 0, -M_PI / 2, 3.1, -M_PI / 2, 0, 0;
  EXPECT_TRUE(world.inSelfCollision(q));
}

}  // namespace
}  // namespace fmp
