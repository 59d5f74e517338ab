// Typed inserts of the rows several stages write (trajectories, models): one column list each,
// so a column added by a migration is bound in one place.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "fmp/db/database.h"

namespace fmp::db {

/// A `trajectories` row (db/README.md): the expert's answers and the paths fmp eval stores.
struct TrajectoryRow {
  int64_t run_id{0};
  int64_t problem_id{0};
  std::string planner;
  std::string status;
  std::optional<Eigen::MatrixXd> waypoints;  ///< T x dof, rad; none when the planner failed
  double time_s{0.0};
  std::optional<double> length_rad, smoothness, jerk;
  std::string solver_stats_json{"{}"};
  int64_t seed{0};
  std::string config_hash;
  int attempts{1};
};

/// Inserts `row` and returns its id (inside the caller's transaction, if any).
int64_t insertTrajectory(Database& db, const TrajectoryRow& row);

/// A `models` row: a trained policy file (fmp train, or the copy fmp eval keeps).
struct ModelRow {
  int64_t run_id{0};
  std::string name;
  std::string path;
  std::optional<std::string> file_hash;
  std::string config_json;
  std::string normalization_json;
  std::string stats_json;
  std::string dataset_hash;
};

/// Inserts `row` and returns its id.
int64_t insertModel(Database& db, const ModelRow& row);

}  // namespace fmp::db
