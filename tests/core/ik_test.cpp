// Inverse kinematics: reaches FK poses of random configurations, respects limits, reports misses.
#include "fmp/core/ik.h"

#include <gtest/gtest.h>

#include "test_paths.h"

namespace fmp {
namespace {

TEST(Ik, RecoversPosesOfRandomConfigurations) {
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  KinematicsData data(robot);
  Rng rng(17);
  int solved = 0;
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd q = robot.randomConfiguration(rng);
    forwardKinematics(robot, data, q);
    const Eigen::Isometry3d target = endEffectorPose(robot, data);
    const IkResult r = solveIk(robot, target, robot.neutralConfiguration(), rng);
    if (r.status != IkStatus::Solved) continue;
    ++solved;
    forwardKinematics(robot, data, r.q);  // throws if outside the limits
    EXPECT_LT((endEffectorPose(robot, data).translation() - target.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(endEffectorPose(robot, data).linear().transpose() * target.linear())
                  .angle(),
              1e-3);
  }
  EXPECT_GE(solved, 48);
}

TEST(Ik, PrefersTheTurnNearestTheSeed) {
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  KinematicsData data(robot);
  Eigen::VectorXd q(6);
  q << 0.3, -1.2, 1.4, -1.7, -1.5, 2 * M_PI - 0.1;  // wrist 3 almost a full turn
  forwardKinematics(robot, data, q);
  Eigen::VectorXd seed = q;
  seed[5] = 0.0;
  Rng rng(2);
  const IkResult r = solveIk(robot, endEffectorPose(robot, data), seed, rng);
  ASSERT_EQ(r.status, IkStatus::Solved);
  EXPECT_NEAR(r.q[5], -0.1, 1e-3);  // not 2π − 0.1
}

TEST(Ik, UnreachablePoseIsNotConverged) {
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0, 0.2);  // beyond the 0.85 m reach
  Rng rng(1);
  IkSettings settings;
  settings.restarts = 3;
  const IkResult r = solveIk(robot, far, robot.neutralConfiguration(), rng, settings);
  EXPECT_EQ(r.status, IkStatus::NotConverged);
  EXPECT_GT(r.position_error_m, 1.0);
  EXPECT_EQ(r.attempts, 4);
}

}  // namespace
}  // namespace fmp
