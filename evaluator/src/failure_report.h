// The report's failure breakdown: where the chosen paths of failed tasks first collide, which
// body, how deep, and how far they are from the expert's path of the same problem.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "fmp/db/database.h"

namespace fmp::evaluator {

/// Writes "### Why tasks fail" for the eval runs (id, label) that have failed tasks: per
/// planner, collisions (scene / self), the bodies that collide first, where along the path
/// (quartiles of the first contact's position, 0 = start, 1 = end) and how deep, the goal misses,
/// and the mean joint distance of the failed paths to the `expert` path of the same problem when
/// the results hold one. Reads eval_results.details_json's first_contact (rows written since it
/// exists; older rows count as "not recorded").
void writeFailureBreakdown(std::ostream& out, db::Database& db,
                           const std::vector<std::pair<int64_t, std::string>>& runs);

/// Mean distance (rad, joint-space L2) between two paths resampled to `points` evenly spaced
/// positions of their waypoint index (0 and 1 at their ends); NaN when either is empty.
double meanPathDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, int points = 50);

}  // namespace fmp::evaluator
