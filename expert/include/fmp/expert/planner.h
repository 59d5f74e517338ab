// OMPL geometric planners over the robot's joint space; validity and motions from a hot-loop
// checker.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fmp/core/collision_checker.h"
#include "fmp/core/deadline.h"
#include "fmp/core/path_metrics.h"

namespace fmp::expert {

/// RRT-Connect's default step. OMPL's is a fifth of the joint space's extent, 5.8 rad for a
/// UR5e's ±2π joints: one extension can cross the whole reachable workspace, and a narrow passage
/// (a shelf's slot) is found only by luck. With 2 rad, on three sets and three seeds each (5 s,
/// one worker): a vendor-mesh UR5e 117 -> 119 of 120 solved, a 7-DOF mesh arm 117 -> 120,
/// heldout-v1 median 0.86 -> 0.52 ms (docs/results/real-robots/, third pass).
constexpr double kRrtcRangeRad = 2.0;

struct PlannerSettings {
  std::string planner{"rrtc"};  ///< see availablePlanners()
  double time_limit_s{5.0};
  double motion_resolution_rad{0.01};  ///< motion validation step (converted to OMPL's fraction)
  /// Planner step size (rad, Euclidean in joint space); 0 = the default: kRrtcRangeRad for rrtc,
  /// OMPL's own for the others. rrtc, rrt, rrtstar, informedrrtstar, kpiece, lbkpiece, est and
  /// sbl take it; bitstar and prm have none and refuse one (fmp::Error).
  double range_rad{0.0};
  int shortcut_iterations{60};  ///< 0 disables shortcutting
  /// A shortcut is taken only when every configuration on it keeps this scene clearance (m);
  /// 0: collision-free is enough. The expert keeps a margin above its d_safe, so the seed it
  /// hands the optimiser does not start by violating the clearance constraints.
  double shortcut_clearance_m{0.0};
  uint64_t seed{1};  ///< drives the state sampler and the shortcutting
  /// A caller's wall-clock stop (e.g. the evaluator's task timeout): planning ends at the
  /// earlier of it and time_limit_s, and shortcutting stops there with the path it has. A
  /// planning stopped by the deadline (not by time_limit_s) is a Timeout, even with a path.
  /// Not a result-determining setting (not hashed).
  Deadline deadline;
};

enum class PlanStatus { Solved, Timeout, InvalidStart, InvalidGoal };

const char* planStatusName(PlanStatus status);

struct PlanResult {
  PlanStatus status{PlanStatus::Timeout};
  JointPath raw;         ///< as the planner returned it
  JointPath simplified;  ///< after shortcutting (== raw when disabled)
  double plan_time_s{0.0};
  double simplify_time_s{0.0};
};

/// The step the planner gets: `range_rad` when given, else kRrtcRangeRad for rrtc, else 0
/// (OMPL's own default).
double effectiveRangeRad(const PlannerSettings& settings);

/// "rrtc", "rrt", "rrtstar", "bitstar", "prm", "kpiece", "est", "lbkpiece", "sbl",
/// "informedrrtstar".
std::vector<std::string> availablePlanners();

/// Plans in the checker's current scene. States are checked with `inCollision` and motions with
/// `segmentFree` at `motion_resolution_rad` (the same per-joint rule as the verification), so
/// the checker's batched motion check serves OMPL directly. The checker is used (not copied):
/// give each thread its own clone. OMPL's global RNG seed should be set once per process with
/// `seedOmpl` before any planner exists; per-problem streams come from `settings.seed`.
PlanResult planPath(CollisionChecker& world, const Eigen::VectorXd& start,
                    const Eigen::VectorXd& goal, const PlannerSettings& settings);

/// Seeds OMPL's process-wide RNG; call once, before any OMPL object exists.
void seedOmpl(uint64_t seed);

/// Random shortcutting with a seeded RNG: repeatedly joins two random points of the path when
/// the straight segment between them is valid at `resolution_rad`.
JointPath shortcutPath(CollisionChecker& world, const JointPath& path, int iterations,
                       double resolution_rad, uint64_t seed, double clearance_m = 0.0,
                       const Deadline& deadline = Deadline());

}  // namespace fmp::expert
