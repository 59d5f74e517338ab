// Forward kinematics over the topologically ordered joint list, and point Jacobians.
#include "fmp/core/kinematics.h"

#include "fmp/core/error.h"

namespace fmp {

KinematicsData::KinematicsData(const RobotModel& model)
    : base_T_link(model.links().size(), Eigen::Isometry3d::Identity()),
      joint_values(model.joints().size(), 0.0) {}

namespace {

Eigen::Isometry3d jointMotion(const Joint& joint, double value) {
  Eigen::Isometry3d t = joint.parent_T_joint;
  switch (joint.type) {
    case JointType::Revolute:
    case JointType::Continuous:
      t.linear() = t.linear() * Eigen::AngleAxisd(value, joint.axis).toRotationMatrix();
      break;
    case JointType::Prismatic:
      t.translation() += t.linear() * (joint.axis * value);
      break;
    case JointType::Fixed:
      break;
  }
  return t;
}

/// The q column that moves joint `j` and the rate it moves with (mimic joints follow their
/// source); -1 when the joint is held.
int qColumn(const std::vector<Joint>& joints, const Joint& j, double& scale) {
  scale = 1.0;
  if (j.mimic_of < 0) return j.chain_index;
  scale = j.mimic_multiplier;
  return joints[static_cast<size_t>(j.mimic_of)].chain_index;
}

}  // namespace

void forwardKinematicsUnchecked(const RobotModel& model, KinematicsData& data,
                                const Eigen::VectorXd& q) {
  if (q.size() != model.dof()) model.checkConfiguration(q);  // throws with the sizes
  const std::vector<Joint>& joints = model.joints();
  const size_t n = joints.size();
  for (size_t i = 0; i < n; ++i) {
    const Joint& j = joints[i];
    data.joint_values[i] = j.chain_index >= 0 ? q[j.chain_index] : j.held_value;
  }
  for (size_t i = 0; i < n; ++i) {
    const Joint& j = joints[i];
    if (j.mimic_of >= 0) {
      data.joint_values[i] =
          j.mimic_multiplier * data.joint_values[static_cast<size_t>(j.mimic_of)] + j.mimic_offset;
    }
  }
  std::vector<Eigen::Isometry3d>& pose = data.base_T_link;
  pose[0].setIdentity();
  for (size_t i = 0; i < n; ++i) {
    const Joint& j = joints[i];
    pose[static_cast<size_t>(j.child_link)] =
        pose[static_cast<size_t>(j.parent_link)] * jointMotion(j, data.joint_values[i]);
  }
  if (model.baseLink() != 0) {
    const Eigen::Isometry3d base_T_root = pose[static_cast<size_t>(model.baseLink())].inverse();
    for (Eigen::Isometry3d& p : pose) p = base_T_root * p;
  }
}

void forwardKinematics(const RobotModel& model, KinematicsData& data, const Eigen::VectorXd& q) {
  model.checkConfiguration(q, 1e-6);
  forwardKinematicsUnchecked(model, data, q);
}

Eigen::Matrix<double, 3, Eigen::Dynamic> pointJacobianBase(const RobotModel& model,
                                                           const KinematicsData& data, int link,
                                                           const Eigen::Vector3d& point_base) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac =
      Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, model.dof());
  const std::vector<Joint>& joints = model.joints();
  for (int ji : model.ancestorJoints(link)) {
    const Joint& j = joints[static_cast<size_t>(ji)];
    double scale = 1.0;
    const int column = qColumn(joints, j, scale);
    if (column < 0) continue;  // held joint: does not move with q
    const Eigen::Isometry3d& frame = data.base_T_link[static_cast<size_t>(j.child_link)];
    const Eigen::Vector3d axis = frame.linear() * j.axis;
    if (j.type == JointType::Prismatic) {
      jac.col(column) += scale * axis;
    } else {
      jac.col(column) += scale * axis.cross(point_base - frame.translation());
    }
  }
  return jac;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> pointJacobian(const RobotModel& model,
                                                       const KinematicsData& data, int link,
                                                       const Eigen::Vector3d& point_link) {
  const Eigen::Vector3d point_base = data.base_T_link[static_cast<size_t>(link)] * point_link;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac(6, model.dof());
  jac.topRows<3>() = pointJacobianBase(model, data, link, point_base);
  jac.bottomRows<3>().setZero();
  const std::vector<Joint>& joints = model.joints();
  for (int ji : model.ancestorJoints(link)) {
    const Joint& j = joints[static_cast<size_t>(ji)];
    if (j.type == JointType::Prismatic) continue;
    double scale = 1.0;
    const int column = qColumn(joints, j, scale);
    if (column < 0) continue;
    jac.col(column).tail<3>() +=
        scale * (data.base_T_link[static_cast<size_t>(j.child_link)].linear() * j.axis);
  }
  return jac;
}

}  // namespace fmp
