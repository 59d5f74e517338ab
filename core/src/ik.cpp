// Damped-least-squares IK with joint-limit clamping and random restarts.
#include "fmp/core/ik.h"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace fmp {
namespace {

/// 6-vector error (position; rotation as angle-axis), base frame.
Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& current,
                                      const Eigen::Isometry3d& target) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - current.translation();
  const Eigen::AngleAxisd rot(target.linear() * current.linear().transpose());
  e.tail<3>() = rot.axis() * rot.angle();
  return e;
}

/// Joints with more than a full turn of range reach the same pose at q ± 2π: pick the
/// representation nearest the seed, so goals do not ask for needless full turns.
Eigen::VectorXd nearestEquivalent(const RobotModel& model, Eigen::VectorXd q,
                                  const Eigen::VectorXd& seed) {
  for (int j = 0; j < model.dof(); ++j) {
    const Joint& joint =
        model.joints()[static_cast<size_t>(model.chainJoints()[static_cast<size_t>(j)])];
    if (joint.type == JointType::Prismatic) continue;
    const double lo = model.lowerLimits()[j], hi = model.upperLimits()[j];
    const double turns = std::round((seed[j] - q[j]) / (2 * M_PI));
    for (double k : {turns, turns - 1, turns + 1}) {
      const double candidate = q[j] + 2 * M_PI * k;
      if (candidate >= lo && candidate <= hi &&
          std::abs(candidate - seed[j]) < std::abs(q[j] - seed[j]))
        q[j] = candidate;
    }
  }
  return q;
}

}  // namespace

IkResult solveIk(const RobotModel& model, const Eigen::Isometry3d& base_T_target,
                 const Eigen::VectorXd& seed, Rng& rng, const IkSettings& settings) {
  KinematicsData data(model);
  IkResult best;
  best.position_error_m = best.rotation_error_rad = std::numeric_limits<double>::infinity();
  const int tip = model.tipLink();
  const Eigen::VectorXd& lo = model.lowerLimits();
  const Eigen::VectorXd& hi = model.upperLimits();
  const double lambda2 = settings.damping * settings.damping;
  for (int attempt = 0; attempt <= settings.restarts; ++attempt) {
    Eigen::VectorXd q = attempt == 0 ? seed : model.randomConfiguration(rng);
    q = q.cwiseMax(lo).cwiseMin(hi);
    for (int it = 0; it < settings.max_iterations; ++it) {
      ++best.iterations;
      forwardKinematicsUnchecked(model, data, q);
      const Eigen::Matrix<double, 6, 1> e =
          poseError(data.base_T_link[static_cast<size_t>(tip)], base_T_target);
      const double pos = e.head<3>().norm(), rot = e.tail<3>().norm();
      if (pos + rot < best.position_error_m + best.rotation_error_rad) {
        best.q = q;
        best.position_error_m = pos;
        best.rotation_error_rad = rot;
      }
      if (pos < settings.position_tolerance_m && rot < settings.rotation_tolerance_rad) {
        best.status = IkStatus::Solved;
        best.attempts = attempt + 1;
        best.q = nearestEquivalent(model, q, seed);
        best.position_error_m = pos;
        best.rotation_error_rad = rot;
        return best;
      }
      const Eigen::Matrix<double, 6, Eigen::Dynamic> jac =
          pointJacobian(model, data, tip, Eigen::Vector3d::Zero());
      const Eigen::Matrix<double, 6, 6> jjt =
          jac * jac.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
      Eigen::VectorXd dq = jac.transpose() * jjt.ldlt().solve(e);
      const double step = dq.cwiseAbs().maxCoeff();
      if (step > settings.max_step_rad) dq *= settings.max_step_rad / step;
      q = (q + dq).cwiseMax(lo).cwiseMin(hi);
    }
  }
  best.attempts = settings.restarts + 1;
  return best;
}

nlohmann::json IkChoice::toJson() const {
  return {{"rule", "closest valid to the reference"},
          {"solutions", solutions},
          {"valid", valid},
          {"attempts", attempts},
          {"distance_rad", distance_rad},
          {"chosen_valid", chosen_valid}};
}

IkChoice solveIkChoice(const RobotModel& model, const Eigen::Isometry3d& base_T_target,
                       const Eigen::VectorXd& reference, Rng& rng,
                       const std::function<bool(const Eigen::VectorXd&)>& valid,
                       const IkChoiceSettings& settings) {
  IkSettings one = settings.ik;
  one.restarts = 0;
  IkChoice choice;
  IkResult closest_miss;  // the best failed run, returned when no run reaches the pose
  closest_miss.position_error_m = std::numeric_limits<double>::infinity();
  for (int attempt = 0; attempt < settings.attempts &&
                        static_cast<int>(choice.candidates.size()) < settings.solutions;
       ++attempt) {
    ++choice.attempts;
    const Eigen::VectorXd start = attempt == 0 ? reference : model.randomConfiguration(rng);
    IkResult r = solveIk(model, base_T_target, start, rng, one);
    if (r.status != IkStatus::Solved) {
      if (r.position_error_m + r.rotation_error_rad <
          closest_miss.position_error_m + closest_miss.rotation_error_rad)
        closest_miss = r;
      continue;
    }
    // The representation of a wrapping joint nearest the reference, not the run's start.
    r.q = nearestEquivalent(model, r.q, reference);
    const bool seen =
        std::any_of(choice.candidates.begin(), choice.candidates.end(), [&](const IkResult& f) {
          return (f.q - r.q).cwiseAbs().maxCoeff() < settings.distinct_rad;
        });
    if (!seen) choice.candidates.push_back(std::move(r));
  }
  choice.solutions = static_cast<int>(choice.candidates.size());
  if (choice.candidates.empty()) {
    choice.result = closest_miss;
    choice.result.attempts = choice.attempts;
    return choice;
  }
  return rechooseIk(std::move(choice), reference, valid);
}

IkChoice rechooseIk(IkChoice choice, const Eigen::VectorXd& reference,
                    const std::function<bool(const Eigen::VectorXd&)>& valid) {
  const std::vector<IkResult>& c = choice.candidates;
  if (c.empty()) return choice;
  choice.candidate_valid.clear();
  choice.valid = 0;
  for (const IkResult& r : c) {
    choice.candidate_valid.push_back(!valid || valid(r.q));
    choice.valid += choice.candidate_valid.back();
  }
  size_t best = c.size();
  for (size_t i = 0; i < c.size(); ++i) {
    if (choice.valid > 0 && !choice.candidate_valid[i]) continue;
    if (best == c.size() || (c[i].q - reference).norm() < (c[best].q - reference).norm()) best = i;
  }
  choice.result = c[best];
  choice.result.attempts = choice.attempts;
  choice.distance_rad = (c[best].q - reference).norm();
  choice.chosen_valid = choice.candidate_valid[best];
  return choice;
}

}  // namespace fmp
