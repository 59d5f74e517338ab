// Exact yaw symmetry of a training sample (Torch-free): rotating the scene about the base z axis
// by θ and adding θ to a base joint that turns about that axis gives another valid sample.
#pragma once

#include <optional>
#include <string>

#include "fmp/core/robot_model.h"

namespace fmp::policy {

/// The robot's first planning joint when it is a yaw about the base z axis.
struct YawSymmetry {
  int q_index{0};     ///< position of the joint in q
  double sign{1.0};   ///< +1 when the joint turns about +z, -1 about -z
  double lower{0.0};  ///< the joint's limits
  double upper{0.0};
};

/// The robot's yaw symmetry. Exact when the first planning joint is revolute or continuous,
/// hangs from a body that no planning joint moves, turns about the base z axis through the base
/// origin, and spans at least 2π (so every rotation has a shift of the joint within limits).
/// The fixed base bodies themselves do not turn with the scene: exact while the scene keeps
/// clear of them (it must, for the problem to be valid at all), and so is their point cloud.
/// Throws fmp::Error naming the robot, joint and the failed condition otherwise.
YawSymmetry yawSymmetry(const RobotModel& robot);

/// The shift δ ≡ θ (mod 2π) of the yaw joint that keeps a trajectory whose joint values span
/// [lo, hi] within the limits, the smallest |δ| of the candidates; nullopt when none fits.
std::optional<double> yawShift(const YawSymmetry& yaw, double theta, double lo, double hi);

/// Rotates n points (x, y, z floats) about z by `angle` in place.
void rotateAboutZ(float* points, int n, double angle);

}  // namespace fmp::policy
