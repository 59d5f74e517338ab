// Planners whose candidates come from outside fmp (a Python policy through fmp.evaluate), judged
// as fmp-N's are.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/evaluator/planners.h"

namespace fmp::evaluator {

/// Draws the candidate paths of one task outside fmp (the caller's policy): each a waypoint
/// sequence [K][dof] (rad) starting at the task's start. It may add its own timings to
/// `details` (stored in the task's row) and may throw; its time counts in the task's T.
using CandidateSource =
    std::function<std::vector<JointPath>(const Task& task, nlohmann::json& details)>;

/// The spec of an external planner named `name`, asking for `candidates` (N) paths a task, with
/// `settings` (a JSON object) stored and hashed with its eval run. Its label is "<name>-N" (plus
/// fmp-N's suffixes for its selection, goal completion and checker). Throws fmp::Error for a
/// name that is empty, has characters other than letters, digits and "_.-", or is a built-in
/// planner's (parsePlannerSpec), for candidates < 1, and for settings that are not an object.
PlannerSpec externalPlannerSpec(const std::string& name, int candidates,
                                nlohmann::json settings = nlohmann::json::object());

/// Checks one candidate set against the task: at least one candidate, none of them empty, every
/// waypoint of the robot's `dof`, and each candidate's first waypoint within `start_tolerance_rad`
/// of the task's start on every joint (set exactly to it, so the judged path starts there).
/// Throws fmp::Error naming the candidate, the waypoint and the values otherwise.
void checkCandidates(std::vector<JointPath>& candidates, const Task& task, Eigen::Index dof,
                     double start_tolerance_rad = 1e-4);

/// A planner whose candidates come from `source` and are then chosen as fmp-N chooses among the
/// policy's: best-of-N (config.best_of_n, spec.selection; paper Alg. 3) on the screen checker
/// with the task's deadline, the chosen candidate truncated where it reaches the goal, and goal
/// completion of a satisfied choice (spec.goal_completion) at config.max_step_rad, checked by
/// Bullet at config.motion_resolution_rad. Details: source_s (the source's call), check_s,
/// chosen, satisfied, costs, goal_waypoints, goal_completion, as fmp-N's rows have them.
std::unique_ptr<Planner> makeExternalPlanner(const PlannerSpec& spec, const PlannerConfig& config,
                                             Eigen::Index dof, CandidateSource source);

}  // namespace fmp::evaluator
