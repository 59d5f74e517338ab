// Yaw augmentation: exact for the UR5e (the rotated scene and shifted joint give the same
// geometry), refused with the failed condition for robots where it is not exact.
#include "augment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "db/fixtures.h"
#include "fmp/core/kinematics.h"

namespace fmp::policy {
namespace {

using db::test::errorMessage;
using db::test::hasSubstr;

using fmp::test::ur5e;

/// A two-joint arm: the first joint as given, then an elbow about y.
RobotModel arm(const std::string& first_joint) {
  const std::string xml =
      "<robot name='arm'>"
      "<link name='base'/><link name='l1'><collision><geometry><box size='0.1 0.1 "
      "0.3'/></geometry></collision></link>"
      "<link name='l2'><collision><geometry><box size='0.1 0.1 "
      "0.3'/></geometry></collision></link>" +
      first_joint +
      "<joint name='elbow' type='revolute'><parent link='l1'/><child link='l2'/><origin xyz='0 0 "
      "0.3'/>"
      "<axis xyz='0 1 0'/><limit lower='-3' upper='3' effort='1' velocity='1'/></joint></robot>";
  return RobotModel::fromUrdfString(xml, "arm.urdf", ".");
}

std::string joint(const std::string& type, const std::string& axis, const std::string& xyz,
                  double lo, double hi) {
  return "<joint name='yaw' type='" + type +
         "'><parent link='base'/><child link='l1'/><origin xyz='" + xyz + "'/><axis xyz='" + axis +
         "'/><limit lower='" + std::to_string(lo) + "' upper='" + std::to_string(hi) +
         "' effort='1' velocity='1'/></joint>";
}

TEST(YawAugment, Ur5eBaseJointIsAnExactYaw) {
  const YawSymmetry y = yawSymmetry(ur5e());
  EXPECT_EQ(y.q_index, 0);
  EXPECT_NEAR(y.lower, -2 * M_PI, 1e-9);
  EXPECT_NEAR(y.upper, 2 * M_PI, 1e-9);
  // Exactness: every link the base joint moves, at q + δ e0, is Rz(sign δ) times its pose at q.
  KinematicsData a(ur5e()), b(ur5e());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(6);
    for (int j = 0; j < 6; ++j) q[j] = u(rng);
    const double delta = u(rng);
    Eigen::VectorXd qs = q;
    qs[0] += delta;
    forwardKinematicsUnchecked(ur5e(), a, q);
    forwardKinematicsUnchecked(ur5e(), b, qs);
    const Eigen::Isometry3d rz(Eigen::AngleAxisd(y.sign * delta, Eigen::Vector3d::UnitZ()));
    int moved = 0;
    for (size_t l = 0; l < ur5e().links().size(); ++l) {
      const bool moves = !ur5e().ancestorJoints(static_cast<int>(l)).empty();
      const Eigen::Isometry3d expect = moves ? rz * a.base_T_link[l] : a.base_T_link[l];
      EXPECT_LT((expect.matrix() - b.base_T_link[l].matrix()).cwiseAbs().maxCoeff(), 1e-12)
          << ur5e().links()[l].name;
      moved += moves;
    }
    EXPECT_GE(moved, 6);
  }
}

TEST(YawAugment, RefusesRobotsWhereTheRotationIsNotExact) {
  EXPECT_NO_THROW(yawSymmetry(arm(joint("revolute", "0 0 1", "0 0 0.1", -M_PI, M_PI))));
  EXPECT_EQ(yawSymmetry(arm(joint("revolute", "0 0 -1", "0 0 0", -M_PI, M_PI))).sign, -1.0);
  EXPECT_NO_THROW(
      yawSymmetry(arm("<joint name='yaw' type='continuous'><parent link='base'/><child "
                      "link='l1'/><axis xyz='0 0 1'/></joint>")));
  EXPECT_TRUE(hasSubstr(
      errorMessage([] { yawSymmetry(arm(joint("revolute", "1 0 0", "0 0 0", -M_PI, M_PI))); }),
      "first planning joint 'yaw' turns about (1.000000, 0.000000, 0.000000) in the base frame, "
      "not the base z axis"));
  EXPECT_TRUE(hasSubstr(
      errorMessage([] { yawSymmetry(arm(joint("revolute", "0 0 1", "0.1 0 0", -M_PI, M_PI))); }),
      "axis passes 0.100000 m from the base origin"));
  EXPECT_TRUE(hasSubstr(
      errorMessage([] { yawSymmetry(arm(joint("revolute", "0 0 1", "0 0 0", -1.5, 1.5))); }),
      "spans [-1.500000, 1.500000], less than 2π"));
  EXPECT_TRUE(hasSubstr(
      errorMessage([] { yawSymmetry(arm(joint("prismatic", "0 0 1", "0 0 0", -0.5, 0.5))); }),
      "first planning joint 'yaw' is prismatic, not revolute"));
  EXPECT_TRUE(hasSubstr(
      errorMessage([] { yawSymmetry(arm(joint("revolute", "0 0 1", "0 0 0", -1.5, 1.5))); }),
      "robot 'arm' (arm.urdf)"));
}

TEST(YawAugment, ShiftIsTheSmallestEquivalentAngleWithinLimits) {
  YawSymmetry y;
  y.lower = -2 * M_PI;
  y.upper = 2 * M_PI;
  EXPECT_NEAR(*yawShift(y, 3.0, -1.0, 2.0), 3.0, 1e-12);
  EXPECT_NEAR(*yawShift(y, -3.0, -1.0, 2.0), -3.0, 1e-12);
  EXPECT_NEAR(*yawShift(y, 2.0, 3.0, 5.0), 2.0 - 2 * M_PI, 1e-12);  // 5 + 2 is past 2π
  EXPECT_FALSE(yawShift(y, 1.0, -6.0, 6.0).has_value());            // no room to turn at all
  EXPECT_NEAR(*yawShift(y, 0.0, -6.0, 6.0), 0.0, 1e-12);
}

TEST(YawAugment, RotatesPointsAboutZ) {
  float p[6] = {1.0f, 0.0f, 0.5f, 0.0f, 2.0f, -1.0f};
  rotateAboutZ(p, 2, M_PI / 2);
  EXPECT_NEAR(p[0], 0.0f, 1e-7);
  EXPECT_NEAR(p[1], 1.0f, 1e-7);
  EXPECT_FLOAT_EQ(p[2], 0.5f);
  EXPECT_NEAR(p[3], -2.0f, 1e-7);
  EXPECT_NEAR(p[4], 0.0f, 1e-7);
  EXPECT_FLOAT_EQ(p[5], -1.0f);
}

}  // namespace
}  // namespace fmp::policy
