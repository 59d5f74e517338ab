// Best-of-N selection: goal test on the end-effector pose, then δ_safe cost with early exit.
#include "fmp/evaluator/best_of_n.h"

#include <chrono>
#include <cmath>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"

namespace fmp::evaluator {

bool withinLimits(const RobotModel& robot, const Eigen::VectorXd& q) {
  return robot.jointOutsideLimits(q) < 0;
}

const char* selectionName(Selection selection) {
  return selection == Selection::FirstValid ? "first-valid" : "min-cost";
}

Selection parseSelection(const std::string& name) {
  if (name == "first-valid") return Selection::FirstValid;
  if (name == "min-cost") return Selection::MinCost;
  throw Error("--selection " + name + ": expected first-valid or min-cost");
}

int firstGoalWaypoint(const RobotModel& robot, KinematicsData& kin, const JointPath& path,
                      const Eigen::Isometry3d& goal_pose, const GoalTolerance& tolerance) {
  for (size_t t = 1; t < path.size(); ++t) {
    if (path[t].size() != robot.dof()) {
      throw Error("best-of-N: waypoint " + std::to_string(t) + " has " +
                  std::to_string(path[t].size()) + " joints, robot has " +
                  std::to_string(robot.dof()));
    }
    if (!path[t].allFinite()) return -1;
    forwardKinematicsUnchecked(robot, kin, path[t]);
    if (goalError(endEffectorPose(robot, kin), goal_pose).within(tolerance))
      return static_cast<int>(t);
  }
  return -1;
}

BestOfNResult selectBestOfN(CollisionChecker& world, const std::vector<JointPath>& candidates,
                            const Eigen::Isometry3d& goal_pose, const BestOfNSettings& settings,
                            const Deadline& deadline) {
  const auto t0 = std::chrono::steady_clock::now();
  const RobotModel& robot = world.robot();
  KinematicsData kin(robot);
  BestOfNResult result;
  const bool early = settings.selection == Selection::FirstValid;
  BatchOptions batch;
  batch.clearance_m = settings.safety_distance_m;
  batch.include_self = settings.include_self;
  batch.stop_at_first = early;

  int best = -1;  // goal-reaching candidate of least known cost
  int best_cost = 0;
  std::vector<Eigen::VectorXd> waypoints;
  for (size_t i = 0; i < candidates.size(); ++i) {
    if (deadline.passed()) {
      result.stopped_at_deadline = true;
      break;
    }
    const JointPath& path = candidates[i];
    CandidateCheck check;
    if (path.empty()) throw Error("best-of-N: candidate " + std::to_string(i) + " is empty");
    check.goal_waypoint = firstGoalWaypoint(robot, kin, path, goal_pose, settings.goal);
    const bool reaches = check.goal_waypoint >= 0;
    // First-valid never needs the cost of a candidate that misses the goal; min-cost counts all.
    if (reaches || !early) {
      const size_t last = reaches ? static_cast<size_t>(check.goal_waypoint) : path.size() - 1;
      int cost = 0;
      waypoints.clear();
      for (size_t t = 1; t <= last; ++t) {
        if (!withinLimits(robot, path[t])) {
          ++cost;
          if (early) break;
        } else {
          waypoints.push_back(path[t]);
        }
      }
      if (!(early && cost > 0)) {
        const BatchResult b = world.checkBatch(waypoints, batch);
        cost += b.flagged_count;
        check.configurations_checked = b.checked;
      }
      check.cost = cost;
      check.cost_exact = !early || cost == 0;
      result.configurations_checked += check.configurations_checked;
      if (reaches && (best < 0 || cost < best_cost)) {
        best = static_cast<int>(i);
        best_cost = cost;
      }
    }
    result.checks.push_back(check);
    result.candidates_checked = static_cast<int>(i) + 1;
    if (early && reaches && check.cost == 0) break;
  }
  if (!result.checks.empty()) {
    if (best < 0 && !early) {
      // Nothing reaches the goal: min-cost still returns the cheapest path.
      for (size_t i = 0; i < result.checks.size(); ++i) {
        if (best < 0 || result.checks[i].cost < best_cost) {
          best = static_cast<int>(i);
          best_cost = result.checks[i].cost;
        }
      }
    }
    result.chosen = best >= 0 ? best : 0;
    const CandidateCheck& c = result.checks[static_cast<size_t>(result.chosen)];
    result.satisfied = c.goal_waypoint >= 0 && c.cost == 0;
    const JointPath& p = candidates[static_cast<size_t>(result.chosen)];
    result.path.assign(p.begin(), c.goal_waypoint >= 0 ? p.begin() + c.goal_waypoint + 1 : p.end());
  }
  result.check_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace fmp::evaluator
