// Numerical inverse kinematics: damped least squares on the tip pose with random restarts.
#pragma once

#include <Eigen/Geometry>

#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"

namespace fmp {

struct IkSettings {
  int max_iterations{80};  ///< per attempt
  int restarts{20};        ///< random initial configurations after the seed
  double position_tolerance_m{1e-4};
  double rotation_tolerance_rad{1e-3};
  double damping{0.05};      ///< lambda of (J Jᵀ + λ² I)⁻¹
  double max_step_rad{0.4};  ///< per-iteration joint step clamp
};

enum class IkStatus { Solved, NotConverged };

struct IkResult {
  IkStatus status{IkStatus::NotConverged};
  Eigen::VectorXd q;  ///< best configuration found (within limits)
  double position_error_m{0.0};
  double rotation_error_rad{0.0};
  int attempts{0};
  int iterations{0};
};

/// Finds q (within joint limits) whose tip pose is `base_T_target`. Starts from `seed`, then from
/// random configurations drawn from `rng`. Joints with more than a full turn of range are
/// returned in the 2π-equivalent nearest the seed. Deterministic given seed and rng state.
IkResult solveIk(const RobotModel& model, const Eigen::Isometry3d& base_T_target,
                 const Eigen::VectorXd& seed, Rng& rng, const IkSettings& settings = {});

}  // namespace fmp
