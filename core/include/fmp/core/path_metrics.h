// Joint-space path metrics (ARCHITECTURE.md definitions) and resampling helpers.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace fmp {

using JointPath = std::vector<Eigen::VectorXd>;

/// The dataset's per-joint step (rad): the expert's increment bound between waypoints, and the
/// step C, S, J and classical planners' paths are interpolated to when no model gives one.
constexpr double kDefaultMaxStepRad = 0.12;

/// C = Σ_t ‖q_{t+1} − q_t‖₂ (rad).
double pathLength(const JointPath& path);
/// S = mean_t ‖q_{t+1} − 2q_t + q_{t−1}‖₂ (rad/step²); 0 for fewer than 3 waypoints.
double pathSmoothness(const JointPath& path);
/// J = mean_t ‖q_{t+2} − 3q_{t+1} + 3q_t − q_{t−1}‖₂ (rad/step³); 0 for fewer than 4 waypoints.
double pathJerk(const JointPath& path);
/// Largest per-joint change between consecutive waypoints (rad).
double maxStep(const JointPath& path);

/// Inserts waypoints on every segment so no joint changes by more than `max_step` per step
/// (the dataset step size, before metrics of classical planners' paths).
JointPath interpolateToMaxStep(const JointPath& path, double max_step);
/// `count` waypoints equally spaced in arc length along the path (start and goal kept).
JointPath resampleUniform(const JointPath& path, int count);

}  // namespace fmp
