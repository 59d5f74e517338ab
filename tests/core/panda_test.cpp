// fmp's Panda: FK against Franka's modified-DH parameters, its SRDF, and a planned problem.
#include <gtest/gtest.h>

#include <cmath>

#include "fmp/core/collision_world.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/robot_model.h"
#include "fmp/core/srdf.h"
#include "fmp/expert/planner.h"

namespace fmp {
namespace {

std::string pandaDir() { return std::string(FMP_SOURCE_DIR) + "/robots/panda/"; }

/// Craig's convention: T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i).
Eigen::Isometry3d modifiedDh(double a, double d, double alpha, double theta) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  t.translate(Eigen::Vector3d(a, 0, 0));
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, d));
  return t;
}

/// Franka's published parameters (a_{i-1}, d_i, alpha_{i-1}); the flange is d = 0.107.
Eigen::Vector3d dhFlangePosition(const Eigen::VectorXd& q) {
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) t = t * modifiedDh(a[i], d[i], alpha[i], q[i]);
  return (t * modifiedDh(0, 0.107, 0, 0)).translation();
}

Eigen::VectorXd q7(double a, double b, double c, double d, double e, double f, double g) {
  Eigen::VectorXd q(7);
  q << a, b, c, d, e, f, g;
  return q;
}

const Eigen::VectorXd kReady = q7(0, -0.785, 0, -2.356, 0, 1.571, 0.785);

class PandaTest : public ::testing::Test {
 protected:
  RobotModel robot_ = RobotModel::fromUrdfFile(pandaDir() + "panda.urdf");
};

TEST_F(PandaTest, LoadsWithTheShippedConfig) {
  EXPECT_EQ(robot_.dof(), 7);
  EXPECT_EQ(robot_.links()[static_cast<size_t>(robot_.tipLink())].name, "panda_hand_tcp");
  EXPECT_EQ(robot_.configPath(), pandaDir() + "panda.fmp.json");
  EXPECT_FALSE(robot_.collisionSpheres().empty());
  ASSERT_EQ(robot_.namedStates().count("ready"), 1u);
  EXPECT_TRUE(robot_.neutralConfiguration().isApprox(kReady, 1e-12));
  EXPECT_DOUBLE_EQ(robot_.lowerLimits()[3], -3.0718);
  EXPECT_DOUBLE_EQ(robot_.upperLimits()[5], 3.7525);
}

TEST_F(PandaTest, FlangeMatchesModifiedDh) {
  KinematicsData data(robot_);
  const int flange = robot_.linkIndex("panda_link8");
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(7).cwiseMin(robot_.upperLimits());
  for (const Eigen::VectorXd& q : {zero, q7(0.4, -0.3, 0.7, -1.9, 1.1, 2.2, -0.6),
                                   q7(-2.0, 1.2, -1.5, -0.5, -2.5, 0.3, 2.8)}) {
    forwardKinematics(robot_, data, q);
    EXPECT_LT(
        (data.base_T_link[static_cast<size_t>(flange)].translation() - dhFlangePosition(q)).norm(),
        1e-9)
        << "q = " << q.transpose();
  }
  // Zero pose (joint 4 at its upper limit -0.0698 is the closest to zero it allows): the DH
  // product at exact zero is the textbook (0.088, 0, 0.926).
  EXPECT_LT((dhFlangePosition(Eigen::VectorXd::Zero(7)) - Eigen::Vector3d(0.088, 0, 0.926)).norm(),
            1e-12);
}

TEST_F(PandaTest, ReadyFlangePosition) {
  KinematicsData data(robot_);
  forwardKinematics(robot_, data, kReady);
  const Eigen::Vector3d flange =
      data.base_T_link[static_cast<size_t>(robot_.linkIndex("panda_link8"))].translation();
  // From the DH product, computed once.
  EXPECT_NEAR(flange.x(), 0.307019570052, 1e-9);
  EXPECT_NEAR(flange.y(), 0.0, 1e-9);
  EXPECT_NEAR(flange.z(), 0.590269558277, 1e-9);
}

TEST_F(PandaTest, SrdfGivesTheChainAndReady) {
  const Srdf srdf = readSrdfFile(pandaDir() + "panda.srdf", robot_);
  const SrdfGroup* arm = srdf.findGroup("panda_arm");
  ASSERT_NE(arm, nullptr);
  EXPECT_EQ(arm->base_link, "panda_link0");
  EXPECT_EQ(arm->tip_link, "panda_hand_tcp");
  EXPECT_TRUE(srdf.chainStates(robot_, "panda_arm").at("ready").isApprox(kReady, 1e-15));
  for (const DisabledPair& p : srdf.disabled_pairs) {
    const int a = robot_.links()[static_cast<size_t>(robot_.linkIndex(p.link_a))].body;
    const int b = robot_.links()[static_cast<size_t>(robot_.linkIndex(p.link_b))].body;
    EXPECT_TRUE(a == b || robot_.collisionDisabled(a, b)) << p.link_a << " - " << p.link_b;
  }
}

class PandaPlanTest : public PandaTest {
 protected:
  /// RRT-Connect from ready to the goal; Bullet checks every waypoint and segment.
  void planAndVerify(const std::vector<Obstacle>& obstacles) {
    CollisionWorld world(robot_);
    world.setObstacles(obstacles);
    ASSERT_FALSE(world.inCollision(kReady));
    ASSERT_FALSE(world.inCollision(goal_));
    expert::PlannerSettings settings;
    settings.seed = 7;
    settings.time_limit_s = 20.0;
    const expert::PlanResult r = expert::planPath(world, kReady, goal_, settings);
    ASSERT_EQ(r.status, expert::PlanStatus::Solved);
    ASSERT_GE(r.simplified.size(), 2u);
    EXPECT_TRUE(r.simplified.front().isApprox(kReady));
    EXPECT_TRUE(r.simplified.back().isApprox(goal_));
    CollisionWorld judge(robot_);
    judge.setObstacles(obstacles);
    for (size_t t = 0; t < r.simplified.size(); ++t) {
      EXPECT_LT(robot_.jointOutsideLimits(r.simplified[t]), 0);
      EXPECT_FALSE(judge.inCollision(r.simplified[t]));
      if (t > 0) {
        EXPECT_TRUE(judge.segmentFree(r.simplified[t - 1], r.simplified[t], 0.01));
      }
    }
  }
  Eigen::VectorXd goal_ = q7(1.6, 0.4, 0.3, -1.4, 0.2, 1.9, 0.3);
};

TEST_F(PandaPlanTest, RrtConnectSolvesFromReadyInAnEmptyScene) {
  expert::seedOmpl(1);
  planAndVerify({});
}

TEST_F(PandaPlanTest, RrtConnectGoesAroundABox) {
  expert::seedOmpl(1);
  // The box stands where the hand passes half way along the straight joint-space line.
  KinematicsData data(robot_);
  forwardKinematics(robot_, data, 0.5 * (kReady + goal_));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() =
      data.base_T_link[static_cast<size_t>(robot_.linkIndex("panda_hand"))].translation();
  Obstacle box;
  box.name = "box";
  box.shape = Box{Eigen::Vector3d(0.15, 0.15, 0.15)};
  box.base_T_shape = pose;
  CollisionWorld world(robot_);
  world.addObstacle(box);
  ASSERT_FALSE(world.segmentFree(kReady, goal_, 0.01));
  planAndVerify({box});
}

}  // namespace
}  // namespace fmp
