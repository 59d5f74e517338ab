// Typed inserts of the rows the stages write (trajectories, models, evaluation results): one
// column list each, so a column added by a migration is bound in one place.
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

/// An `eval_results` row: one task of one eval run (fmp eval). The path metrics are NULL when
/// no path was measured.
struct EvalResultRow {
  int64_t eval_run_id{0};
  int64_t problem_id{0};
  std::optional<int64_t> trajectory_id;  ///< the stored path (--store-paths), if any
  std::string status;
  double time_s{0.0};
  bool success_5cm{false}, success_1cm{false};
  std::optional<double> length_rad, smoothness, jerk;
  int64_t candidates_checked{0};
  std::optional<double> min_clearance_m, min_self_clearance_m, max_step_rad;
  std::optional<int64_t> waypoints;
  std::optional<double> goal_distance_rad;
  std::string details_json{"{}"};
  int64_t run_id{0};
};

/// Inserts `row` and returns its id.
int64_t insertEvalResult(Database& db, const EvalResultRow& row);

/// A `diversity_results` row: the spread of one task's N candidates (fmp eval --diversity). The
/// spreads are NULL when the task failed.
struct DiversityResultRow {
  int64_t eval_run_id{0};
  int64_t problem_id{0};
  int64_t run_id{0};
  int64_t candidates{1};
  std::optional<double> joint_diversity_rad, joint_diversity_std, ee_diversity_m, ee_diversity_std;
  int64_t goal_reaching{0}, collision_free{0}, both_ok{0};
  double time_s{0.0};
  std::string details_json{"{}"};
};

/// Inserts `row` and returns its id.
int64_t insertDiversityResult(Database& db, const DiversityResultRow& row);

}  // namespace fmp::db
