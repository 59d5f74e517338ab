// Exact yaw symmetry of training samples (see augment.h).
#include "augment.h"

#include <cmath>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"

namespace fmp::policy {

YawSymmetry yawSymmetry(const RobotModel& robot) {
  const std::string where =
      "--augment yaw: robot '" + robot.name() + "' (" + robot.source() + "): ";
  if (robot.dof() == 0) throw Error(where + "no planning joints");
  const int ji = robot.chainJoints().front();
  const Joint& j = robot.joints()[static_cast<size_t>(ji)];
  const std::string name = "first planning joint '" + j.name + "'";
  if (j.type != JointType::Revolute && j.type != JointType::Continuous)
    throw Error(where + name + " is " + jointTypeName(j.type) +
                ", not revolute: a scene rotation has no joint to absorb it");
  for (int a : robot.ancestorJoints(j.parent_link)) {
    if (robot.joints()[static_cast<size_t>(a)].chain_index >= 0)
      throw Error(where + name + " is moved by planning joint '" +
                  robot.joints()[static_cast<size_t>(a)].name + "'");
  }
  KinematicsData kd(robot);
  forwardKinematicsUnchecked(robot, kd, robot.neutralConfiguration());
  const Eigen::Isometry3d frame =
      kd.base_T_link[static_cast<size_t>(j.parent_link)] * j.parent_T_joint;
  const Eigen::Vector3d axis = frame.linear() * j.axis.normalized();
  if (std::abs(std::abs(axis.z()) - 1.0) > 1e-9) {
    throw Error(
        where + name + " turns about (" + std::to_string(axis.x()) + ", " +
        std::to_string(axis.y()) + ", " + std::to_string(axis.z()) +
        ") in the base frame, not the base z axis: rotating the scene about z is not exact");
  }
  const Eigen::Vector3d at = frame.translation();
  if (std::hypot(at.x(), at.y()) > 1e-9) {
    throw Error(where + name + "'s axis passes " + std::to_string(std::hypot(at.x(), at.y())) +
                " m from the base origin: rotating the scene about the base z axis is not exact");
  }
  YawSymmetry y;
  y.q_index = 0;
  y.sign = axis.z() > 0 ? 1.0 : -1.0;
  y.lower = j.type == JointType::Continuous ? -1e9 : j.lower;
  y.upper = j.type == JointType::Continuous ? 1e9 : j.upper;
  if (y.upper - y.lower < 2 * M_PI - 1e-9) {
    throw Error(where + name + " spans [" + std::to_string(j.lower) + ", " +
                std::to_string(j.upper) +
                "], less than 2π: most rotations would take a trajectory out of the limits");
  }
  return y;
}

std::optional<double> yawShift(const YawSymmetry& yaw, double theta, double lo, double hi) {
  std::optional<double> best;
  for (int m = -3; m <= 3; ++m) {
    const double d = theta + 2 * M_PI * m;
    if (lo + d < yaw.lower || hi + d > yaw.upper) continue;
    if (!best || std::abs(d) < std::abs(*best)) best = d;
  }
  return best;
}

void rotateAboutZ(float* p, int n, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  for (int i = 0; i < n; ++i) {
    const double x = p[3 * i], y = p[3 * i + 1];
    p[3 * i] = static_cast<float>(c * x - s * y);
    p[3 * i + 1] = static_cast<float>(s * x + c * y);
  }
}

}  // namespace fmp::policy
