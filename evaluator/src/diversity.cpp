// Pairwise joint and end-effector diversity of a candidate set, plus goal and cost counts.
#include "fmp/evaluator/diversity.h"

#include <algorithm>

#include "fmp/core/kinematics.h"

namespace fmp::evaluator {

DiversityResult measureDiversity(CollisionWorld& world, const std::vector<JointPath>& candidates,
                                 const Eigen::Isometry3d& goal_pose,
                                 const BestOfNSettings& settings) {
  DiversityResult d;
  d.candidates = static_cast<int>(candidates.size());
  const RobotModel& robot = world.robot();
  KinematicsData kin(robot);
  std::vector<std::vector<Eigen::Vector3d>> tips(candidates.size());
  for (size_t i = 0; i < candidates.size(); ++i) {
    for (const Eigen::VectorXd& q : candidates[i]) {
      forwardKinematicsUnchecked(robot, kin, q);
      tips[i].push_back(endEffectorPose(robot, kin).translation());
    }
  }
  std::vector<double> joint, ee;
  for (size_t i = 0; i < candidates.size(); ++i) {
    for (size_t j = i + 1; j < candidates.size(); ++j) {
      const size_t n = std::min(candidates[i].size(), candidates[j].size());
      if (n == 0) continue;
      double dq = 0, dx = 0;
      for (size_t t = 0; t < n; ++t) {
        dq += (candidates[i][t] - candidates[j][t]).norm();
        dx += (tips[i][t] - tips[j][t]).norm();
      }
      joint.push_back(dq / static_cast<double>(n));
      ee.push_back(dx / static_cast<double>(n));
    }
  }
  d.joint_rad = summarize(joint);
  d.ee_m = summarize(ee);
  BestOfNSettings all = settings;
  all.selection = Selection::MinCost;  // every candidate's cost, no early exit
  const BestOfNResult r = selectBestOfN(world, candidates, goal_pose, all);
  for (const CandidateCheck& c : r.checks) {
    const bool reaches = c.goal_waypoint >= 0;
    const bool free = c.cost == 0;
    d.goal_reaching += reaches ? 1 : 0;
    d.collision_free += free ? 1 : 0;
    d.both += reaches && free ? 1 : 0;
  }
  return d;
}

}  // namespace fmp::evaluator
