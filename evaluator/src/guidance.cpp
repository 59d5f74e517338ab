// Clearance guidance cost and optimiser repair of best-of-N near-misses.
#include "fmp/evaluator/guidance.h"

#include <algorithm>
#include <chrono>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/expert/expert.h"

namespace fmp::evaluator {

double clearanceCost(CollisionChecker& checker, const Eigen::MatrixXd& q, double safety_m,
                     bool include_self, Eigen::MatrixXd* grad) {
  CollisionChecker* c = &checker;
  if (auto* screened = dynamic_cast<ScreenedChecker*>(&checker);
      screened && screened->spheresCoverScene())
    c = &screened->spheres();
  const RobotModel& robot = c->robot();
  if (q.cols() != robot.dof()) {
    throw Error("clearance cost: configurations have " + std::to_string(q.cols()) +
                " joints, robot has " + std::to_string(robot.dof()));
  }
  if (grad) grad->setZero(q.rows(), q.cols());
  double cost = 0;
  for (Eigen::Index r = 0; r < q.rows(); ++r) {
    const Eigen::VectorXd qr = q.row(r).transpose();
    if (!qr.allFinite()) continue;
    const std::vector<Proximity> pairs = c->nearPairs(qr, safety_m, include_self);
    for (const Proximity& p : pairs) {
      if (p.distance_m >= safety_m) continue;
      cost += safety_m - p.distance_m;
      if (!grad) continue;
      // nearPairs left the kinematics at qr.
      const KinematicsData& kin = c->kinematics();
      Eigen::VectorXd dd =
          pointJacobianBase(robot, kin, p.link, p.point_on_link_base).transpose() * p.normal_base;
      if (p.other_link >= 0)
        dd -= pointJacobianBase(robot, kin, p.other_link, p.point_on_other_base).transpose() *
              p.normal_base;
      grad->row(r) -= dd.transpose();  // C falls as d grows
    }
  }
  return cost;
}

RepairOutcome repairCandidates(CollisionWorld& judge, CollisionChecker& screen,
                               const std::vector<JointPath>& candidates,
                               const Eigen::Isometry3d& goal_pose, const Eigen::VectorXd& goal,
                               const BestOfNSettings& selection, const RepairSettings& settings,
                               expert::OptimizerSettings optimizer, double max_step_rad) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  RepairOutcome out;
  // Exact costs of every goal-reaching candidate (min-cost: no early exit).
  BestOfNSettings exact = selection;
  exact.selection = Selection::MinCost;
  const BestOfNResult all = selectBestOfN(screen, candidates, goal_pose, exact);
  std::vector<std::pair<int, size_t>> ranked;  // (cost, index)
  for (size_t i = 0; i < all.checks.size(); ++i) {
    if (all.checks[i].goal_waypoint >= 0) ranked.emplace_back(all.checks[i].cost, i);
  }
  out.eligible = static_cast<int>(ranked.size());
  std::sort(ranked.begin(), ranked.end());
  if (ranked.empty()) {
    out.detail = "no candidate reaches the goal";
    out.time_s = elapsed();
    return out;
  }
  optimizer.keep_initial_clearance = false;  // the seed collides: its rows must reach d_safe
  optimizer.max_step_rad = max_step_rad;
  for (const auto& [cost, index] : ranked) {
    if (out.tried >= settings.candidates) break;
    const double left = settings.budget_s - elapsed();
    if (left <= 0) {
      out.detail = "repair budget spent after " + std::to_string(out.tried) + " candidates";
      break;
    }
    const JointPath& c = candidates[index];
    JointPath seed(c.begin(), c.begin() + all.checks[index].goal_waypoint + 1);
    if ((seed.back() - goal).cwiseAbs().maxCoeff() > 1e-9) seed.push_back(goal);
    optimizer.max_cpu_s = left;
    ++out.tried;
    const expert::OptimizeResult r = expert::optimizeTrajectory(screen, seed, optimizer);
    out.detail = std::string("candidate ") + std::to_string(index) + " (cost " +
                 std::to_string(cost) + "): Ipopt " + r.ipopt_status;
    if (r.path.empty()) continue;
    const expert::Verification v =
        expert::verifyTrajectory(judge, r.path, seed.front(), goal, max_step_rad, 0.01);
    if (!v.ok) {
      out.detail += ", " + v.reason;
      continue;
    }
    out.repaired = true;
    out.path = r.path;
    out.candidate = static_cast<int>(index);
    break;
  }
  out.time_s = elapsed();
  return out;
}

}  // namespace fmp::evaluator
