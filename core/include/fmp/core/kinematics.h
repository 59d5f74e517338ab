// Forward kinematics and geometric Jacobians over a RobotModel (Pinocchio-style Model/Data split).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp {

/// Per-thread kinematics workspace: results of the last forwardKinematics call.
struct KinematicsData {
  explicit KinematicsData(const RobotModel& model);

  std::vector<Eigen::Isometry3d> base_T_link;  ///< every link, in the planning base frame
  std::vector<double> joint_values;            ///< every joint (held, mimic and chain values)
};

/// Computes the pose of every link for the planning configuration q (size dof()).
/// Throws fmp::Error naming the URDF and joint when q has the wrong size or is outside limits.
void forwardKinematics(const RobotModel& model, KinematicsData& data, const Eigen::VectorXd& q);

/// The same without the limit check (still checks the size): for optimisers that step a hair
/// past a bound and for sampling-based checks that generate q inside the limits themselves.
void forwardKinematicsUnchecked(const RobotModel& model, KinematicsData& data,
                                const Eigen::VectorXd& q);

/// Pose of the tip link (end effector) after forwardKinematics.
inline const Eigen::Isometry3d& endEffectorPose(const RobotModel& model,
                                                const KinematicsData& data) {
  return data.base_T_link[model.tipLink()];
}

/// Geometric Jacobian (6 x dof; rows 0-2 linear velocity, rows 3-5 angular velocity, both in the
/// base frame) of the point `point_link` (metres, in `link`'s frame) rigidly attached to `link`,
/// at the configuration of the last forwardKinematics call.
Eigen::Matrix<double, 6, Eigen::Dynamic> pointJacobian(const RobotModel& model,
                                                       const KinematicsData& data, int link,
                                                       const Eigen::Vector3d& point_link);

/// Linear part only (3 x dof), for a point given in the base frame: the optimiser's collision
/// gradient is normalᵀ · J at a witness point.
Eigen::Matrix<double, 3, Eigen::Dynamic> pointJacobianBase(const RobotModel& model,
                                                           const KinematicsData& data, int link,
                                                           const Eigen::Vector3d& point_base);

}  // namespace fmp
