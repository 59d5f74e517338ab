// Inverse kinematics: reaches FK poses of random configurations, respects limits, reports misses.
#include "fmp/core/ik.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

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

Eigen::Isometry3d tipPose(const RobotModel& robot, const Eigen::VectorXd& q) {
  KinematicsData data(robot);
  forwardKinematics(robot, data, q);
  return endEffectorPose(robot, data);
}

TEST(IkChoice, ARedundantArmGetsTheSolutionClosestToTheReference) {
  const RobotModel panda =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/panda/panda.urdf");
  ASSERT_EQ(panda.dof(), 7);
  Eigen::VectorXd goal(7), reference(7);
  goal << 0.4, 0.3, -0.2, -2.0, 0.1, 2.2, 0.6;
  reference << 0.0, -0.6, 0.0, -2.4, 0.0, 1.9, 0.8;  // a ready-like start, far from the goal
  Rng rng(3);
  const IkChoice choice = solveIkChoice(panda, tipPose(panda, goal), reference, rng, {});
  ASSERT_EQ(choice.result.status, IkStatus::Solved);
  ASSERT_GE(choice.solutions, 3) << "a 7-DOF arm reaches a pose in a continuum of ways";
  ASSERT_EQ(choice.candidates.size(), static_cast<size_t>(choice.solutions));
  for (const IkResult& candidate : choice.candidates) {
    const Eigen::VectorXd& q = candidate.q;
    EXPECT_LE(choice.distance_rad, (q - reference).norm() + 1e-12);
    EXPECT_LT((tipPose(panda, q).translation() - tipPose(panda, goal).translation()).norm(), 2e-4);
  }
  EXPECT_NEAR(choice.distance_rad, (choice.result.q - reference).norm(), 1e-12);
  EXPECT_TRUE(choice.chosen_valid);
  const nlohmann::json record = choice.toJson();
  EXPECT_EQ(record["rule"], "closest valid to the reference");
  EXPECT_EQ(record["solutions"], choice.solutions);
  // Same reference and rng seed: the same choice.
  Rng again(3);
  EXPECT_EQ(solveIkChoice(panda, tipPose(panda, goal), reference, again, {}).result.q,
            choice.result.q);
}

TEST(IkChoice, AnInvalidSolutionIsPassedOverAndUsedOnlyWhenNoneIsValid) {
  const RobotModel panda =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/panda/panda.urdf");
  Eigen::VectorXd goal(7), reference(7);
  goal << 0.4, 0.3, -0.2, -2.0, 0.1, 2.2, 0.6;
  reference << 0.0, -0.6, 0.0, -2.4, 0.0, 1.9, 0.8;
  Rng rng(3);
  const IkChoice free = solveIkChoice(panda, tipPose(panda, goal), reference, rng, {});
  ASSERT_GE(free.solutions, 2);
  // Declare the closest solution "in collision": the next closest valid one is chosen.
  const Eigen::VectorXd closest = free.result.q;
  auto not_closest = [&](const Eigen::VectorXd& q) {
    return (q - closest).cwiseAbs().maxCoeff() > 1e-9;
  };
  Rng rng2(3);
  const IkChoice second = solveIkChoice(panda, tipPose(panda, goal), reference, rng2, not_closest);
  ASSERT_EQ(second.result.status, IkStatus::Solved);
  EXPECT_TRUE(second.chosen_valid);
  EXPECT_EQ(second.valid, second.solutions - 1);
  EXPECT_GT(second.distance_rad, free.distance_rad);
  for (size_t i = 0; i < second.candidates.size(); ++i) {
    if (second.candidate_valid[i])
      EXPECT_LE(second.distance_rad, (second.candidates[i].q - reference).norm() + 1e-12);
  }
  // Chosen again among the same candidates with the test: the same choice, no IK run.
  const IkChoice again = rechooseIk(free, reference, not_closest);
  EXPECT_EQ(again.result.q, second.result.q);
  EXPECT_EQ(again.valid, second.valid);
  EXPECT_EQ(again.candidate_valid, second.candidate_valid);
  // Nothing valid: the closest solution all the same, marked as such.
  Rng rng3(3);
  const IkChoice none = solveIkChoice(panda, tipPose(panda, goal), reference, rng3,
                                      [](const Eigen::VectorXd&) { return false; });
  EXPECT_FALSE(none.chosen_valid);
  EXPECT_EQ(none.valid, 0);
  EXPECT_EQ(none.result.q, free.result.q);
}

TEST(IkChoice, AnUnreachablePoseFindsNoSolution) {
  const RobotModel panda =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/panda/panda.urdf");
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 3.0, 0.0, 0.5;
  Rng rng(1);
  IkChoiceSettings few;
  few.attempts = 3;
  const IkChoice choice = solveIkChoice(panda, far, panda.neutralConfiguration(), rng, {}, few);
  EXPECT_EQ(choice.result.status, IkStatus::NotConverged);
  EXPECT_EQ(choice.solutions, 0);
  EXPECT_EQ(choice.attempts, 3);
  EXPECT_GT(choice.result.position_error_m, 1.0);
}

}  // namespace
}  // namespace fmp
