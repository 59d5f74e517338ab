// Numerical inverse kinematics: damped least squares on the tip pose with random restarts.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <nlohmann/json_fwd.hpp>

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

/// How `solveIkChoice` picks among the solutions of an arm that reaches a pose in many ways (a
/// redundant 7-DOF arm's self-motion, a 6-DOF arm's elbow and wrist flips).
struct IkChoiceSettings {
  int solutions{8};  ///< distinct solutions to collect before choosing
  int attempts{24};  ///< IK runs: the first from the reference, then from random configurations
  double distinct_rad{0.05};  ///< solutions whose joints all differ by less than this are one
  IkSettings ik;              ///< each run (its `restarts` are not used: one start per run)
};

/// The chosen solution and how it was chosen.
struct IkChoice {
  IkResult result;   ///< the chosen solution; status NotConverged when no run reached the pose
  int solutions{0};  ///< distinct solutions found
  int valid{0};      ///< of them, accepted by the validity test (collision-free)
  int attempts{0};   ///< IK runs made
  double distance_rad{0.0};  ///< the chosen solution's joint-space distance to the reference
  bool chosen_valid{false};  ///< false: no solution was valid, the closest one is returned
  std::vector<IkResult> candidates;   ///< the distinct solutions, in the order found
  std::vector<bool> candidate_valid;  ///< the validity test's answer for each
  /// {"rule": "closest valid to the reference", solutions, valid, attempts, distance_rad,
  /// chosen_valid}: what a problem or import records about its goal.
  nlohmann::json toJson() const;
};

/// Collects distinct IK solutions of `base_T_target` (run 0 from `reference`, later runs from
/// configurations drawn from `rng`) until `settings.solutions` are found or the runs are spent,
/// then picks, among those `valid` accepts, the one closest to `reference` (Euclidean joint
/// distance; the first found on ties); when none is valid, the closest of all (chosen_valid
/// false). An empty `valid` accepts every solution. Deterministic given reference and rng state.
IkChoice solveIkChoice(const RobotModel& model, const Eigen::Isometry3d& base_T_target,
                       const Eigen::VectorXd& reference, Rng& rng,
                       const std::function<bool(const Eigen::VectorXd&)>& valid,
                       const IkChoiceSettings& settings = {});

/// Chooses among `choice`'s candidates again with another validity test, without an IK run:
/// what solveIkChoice would have chosen with that test (the solutions it collects do not depend
/// on the test). For a pose goal read before its scene is known.
IkChoice rechooseIk(IkChoice choice, const Eigen::VectorXd& reference,
                    const std::function<bool(const Eigen::VectorXd&)>& valid);

}  // namespace fmp
