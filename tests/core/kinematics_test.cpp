// Forward kinematics and Jacobians of fmp's UR5e against the DH product and finite differences.
#include "fmp/core/kinematics.h"

#include <gtest/gtest.h>

#include "fmp/core/error.h"
#include "fmp/core/rng.h"
#include "test_paths.h"

namespace fmp {
namespace {

// Standard DH of the UR5e, written independently of the URDF.
Eigen::Isometry3d dhFlange(const Eigen::VectorXd& q) {
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    t = t * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(a[i], 0, d[i]) * Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
  }
  return t;
}

class Ur5eKinematics : public ::testing::Test {
 protected:
  RobotModel dut_ = RobotModel::fromUrdfFile(test::ur5eUrdf());
};

TEST_F(Ur5eKinematics, ZeroConfigurationMatchesPublishedToolPosition) {
  KinematicsData data(dut_);
  forwardKinematics(dut_, data, Eigen::VectorXd::Zero(6));
  const Eigen::Vector3d p = endEffectorPose(dut_, data).translation();
  // UR5e at zero: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  EXPECT_NEAR(p.x(), -0.8172, 1e-12);
  EXPECT_NEAR(p.y(), -0.2329, 1e-12);
  EXPECT_NEAR(p.z(), 0.0628, 1e-12);
}

TEST_F(Ur5eKinematics, MatchesDhProductAtRandomConfigurations) {
  KinematicsData data(dut_);
  Rng rng(7);
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = dut_.randomConfiguration(rng);
    forwardKinematics(dut_, data, q);
    const Eigen::Isometry3d expected = dhFlange(q);
    const Eigen::Isometry3d& got = data.base_T_link[static_cast<size_t>(dut_.linkIndex("flange"))];
    EXPECT_LT((got.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "sample " << k;
    EXPECT_LT((endEffectorPose(dut_, data).matrix() - expected.matrix()).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST_F(Ur5eKinematics, KnownPoseAtHome) {
  // q = (0, -pi/2, 0, -pi/2, 0, 0): upper arm and forearm vertical.
  Eigen::VectorXd q(6);
  q << 0, -M_PI / 2, 0, -M_PI / 2, 0, 0;
  KinematicsData data(dut_);
  forwardKinematics(dut_, data, q);
  const Eigen::Vector3d p = endEffectorPose(dut_, data).translation();
  // Wrist 1 at -pi/2 points the wrist up: x = 0, y = -(d4 + d6), z = d1 - a2 - a3 + d5.
  EXPECT_NEAR(p.x(), 0.0, 1e-9);
  EXPECT_NEAR(p.y(), -0.2329, 1e-9);
  EXPECT_NEAR(p.z(), 0.1625 + 0.425 + 0.3922 + 0.0997, 1e-9);
}

TEST_F(Ur5eKinematics, JacobianMatchesFiniteDifferences) {
  KinematicsData data(dut_), moved(dut_);
  Rng rng(3);
  const int link = dut_.linkIndex("wrist_2_link");
  const Eigen::Vector3d point(0.01, -0.02, 0.05);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q = dut_.randomConfiguration(rng) * 0.9;
    forwardKinematics(dut_, data, q);
    const Eigen::Matrix<double, 6, Eigen::Dynamic> jac = pointJacobian(dut_, data, link, point);
    const double h = 1e-7;
    for (int i = 0; i < 6; ++i) {
      Eigen::VectorXd qh = q;
      qh[i] += h;
      forwardKinematics(dut_, moved, qh);
      const Eigen::Vector3d v =
          (moved.base_T_link[link] * point - data.base_T_link[link] * point) / h;
      const Eigen::AngleAxisd w(data.base_T_link[link].linear().transpose() *
                                moved.base_T_link[link].linear());
      const Eigen::Vector3d omega = data.base_T_link[link].linear() * (w.axis() * w.angle() / h);
      EXPECT_LT((jac.col(i).head<3>() - v).norm(), 1e-5) << "joint " << i;
      EXPECT_LT((jac.col(i).tail<3>() - omega).norm(), 1e-5) << "joint " << i;
    }
    const Eigen::Vector3d point_base = data.base_T_link[link] * point;
    EXPECT_LT((pointJacobianBase(dut_, data, link, point_base) - jac.topRows<3>()).norm(), 1e-12);
  }
}

TEST_F(Ur5eKinematics, WrongSizeNamesTheFileAndJointCount) {
  KinematicsData data(dut_);
  try {
    forwardKinematics(dut_, data, Eigen::VectorXd::Zero(5));
    FAIL() << "expected fmp::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("ur5e.urdf"), std::string::npos) << msg;
    EXPECT_NE(msg.find("has 5 values"), std::string::npos) << msg;
    EXPECT_NE(msg.find("6 joints"), std::string::npos) << msg;
  }
}

TEST_F(Ur5eKinematics, OutsideLimitsNamesTheJoint) {
  KinematicsData data(dut_);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[2] = 3.5;  // elbow limited to +-pi
  try {
    forwardKinematics(dut_, data, q);
    FAIL() << "expected fmp::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("elbow_joint"), std::string::npos) << msg;
    EXPECT_NE(msg.find("3.5"), std::string::npos) << msg;
  }
  q[2] = std::nan("");
  EXPECT_THROW(forwardKinematics(dut_, data, q), Error);
}

TEST(TreeKinematics, HeldAndMimicJointsMoveTheGripper) {
  RobotLoadOptions options;
  options.tip_link = "tcp";
  options.held_joint_values["finger_left_joint"] = 0.03;
  const RobotModel dut =
      RobotModel::fromUrdfFile(test::robotFixture("arm_with_gripper.urdf"), options);
  ASSERT_EQ(dut.dof(), 3);  // rail, j1, j2
  KinematicsData data(dut);
  forwardKinematics(dut, data, Eigen::Vector3d(0.5, 0, 0));
  // rail 0.5 + arm 0.5 + 0.4 along x; sensor turns z onto x; palm 0.03 and tcp 0.1 further.
  EXPECT_NEAR(endEffectorPose(dut, data).translation().x(), 0.5 + 0.5 + 0.4 + 0.03 + 0.1, 1e-12);
  EXPECT_NEAR(endEffectorPose(dut, data).translation().z(), 0.2, 1e-12);
  const double left_y = data.base_T_link[dut.linkIndex("finger_left")].translation().y();
  const double right_y = data.base_T_link[dut.linkIndex("finger_right")].translation().y();
  EXPECT_NEAR(left_y, 0.01 + 0.03, 1e-12);
  EXPECT_NEAR(right_y, -0.01 - 0.03, 1e-12);  // mimic follows the left finger
  // A base link inside the tree: poses are expressed in it.
  RobotLoadOptions from_arm = options;
  from_arm.base_link = "arm_base";  // the rail is now above the base: held
  from_arm.held_joint_values["rail"] = 0.5;
  const RobotModel arm =
      RobotModel::fromUrdfFile(test::robotFixture("arm_with_gripper.urdf"), from_arm);
  KinematicsData arm_data(arm);
  forwardKinematics(arm, arm_data, Eigen::Vector2d(M_PI / 2, 0));
  EXPECT_NEAR(endEffectorPose(arm, arm_data).translation().y(), 1.03, 1e-12);
  EXPECT_NEAR(endEffectorPose(arm, arm_data).translation().z(), 0.1, 1e-12);
}

}  // namespace
}  // namespace fmp
