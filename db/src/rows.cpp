// Typed inserts (see rows.h).
#include "fmp/db/rows.h"

#include "fmp/db/blob.h"

namespace fmp::db {

namespace {

void bindOptional(Statement& st, int index, const std::optional<double>& v) {
  if (v) {
    st.bind(index, *v);
  } else {
    st.bindNull(index);
  }
}

void bindOptional(Statement& st, int index, const std::optional<int64_t>& v) { st.bind(index, v); }

}  // namespace

int64_t insertTrajectory(Database& db, const TrajectoryRow& r) {
  Statement st = db.prepare(
      "INSERT INTO trajectories (run_id, problem_id, planner, status, waypoints, waypoints_shape, "
      "time_s, length_rad, "
      "smoothness, jerk, solver_stats_json, seed, config_hash, attempts) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)");
  st.bind(1, r.run_id);
  st.bind(2, r.problem_id);
  st.bind(3, r.planner);
  st.bind(4, r.status);
  if (r.waypoints) {
    bindArray(st, 5, 6, encodeF64Matrix(*r.waypoints));
  } else {
    st.bindNull(5);
    st.bindNull(6);
  }
  st.bind(7, r.time_s);
  bindOptional(st, 8, r.length_rad);
  bindOptional(st, 9, r.smoothness);
  bindOptional(st, 10, r.jerk);
  st.bind(11, r.solver_stats_json);
  st.bind(12, r.seed);
  st.bind(13, r.config_hash);
  st.bind(14, r.attempts);
  st.run();
  return db.lastInsertId();
}

int64_t insertModel(Database& db, const ModelRow& r) {
  Statement st = db.prepare(
      "INSERT INTO models (run_id, name, path, file_hash, config_json, normalization_json, "
      "stats_json, dataset_hash) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
  st.bind(1, r.run_id);
  st.bind(2, r.name);
  st.bind(3, r.path);
  if (r.file_hash) {
    st.bind(4, *r.file_hash);
  } else {
    st.bindNull(4);
  }
  st.bind(5, r.config_json);
  st.bind(6, r.normalization_json);
  st.bind(7, r.stats_json);
  st.bind(8, r.dataset_hash);
  st.run();
  return db.lastInsertId();
}

int64_t insertEvalResult(Database& db, const EvalResultRow& r) {
  Statement st = db.prepare(
      "INSERT INTO eval_results (eval_run_id, problem_id, trajectory_id, status, time_s, "
      "success_5cm, success_1cm, length_rad, smoothness, jerk, candidates_checked, "
      "min_clearance_m, details_json, run_id, min_self_clearance_m, max_step_rad, waypoints, "
      "goal_distance_rad) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)");
  st.bind(1, r.eval_run_id);
  st.bind(2, r.problem_id);
  bindOptional(st, 3, r.trajectory_id);
  st.bind(4, r.status);
  st.bind(5, r.time_s);
  st.bind(6, r.success_5cm ? 1 : 0);
  st.bind(7, r.success_1cm ? 1 : 0);
  bindOptional(st, 8, r.length_rad);
  bindOptional(st, 9, r.smoothness);
  bindOptional(st, 10, r.jerk);
  st.bind(11, r.candidates_checked);
  bindOptional(st, 12, r.min_clearance_m);
  st.bind(13, r.details_json);
  st.bind(14, r.run_id);
  bindOptional(st, 15, r.min_self_clearance_m);
  bindOptional(st, 16, r.max_step_rad);
  bindOptional(st, 17, r.waypoints);
  bindOptional(st, 18, r.goal_distance_rad);
  st.run();
  return db.lastInsertId();
}

int64_t insertDiversityResult(Database& db, const DiversityResultRow& r) {
  Statement st = db.prepare(
      "INSERT INTO diversity_results (eval_run_id, problem_id, run_id, candidates, "
      "joint_diversity_rad, joint_diversity_std, ee_diversity_m, ee_diversity_std, goal_reaching, "
      "collision_free, both_ok, time_s, details_json) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
  st.bind(1, r.eval_run_id);
  st.bind(2, r.problem_id);
  st.bind(3, r.run_id);
  st.bind(4, r.candidates);
  bindOptional(st, 5, r.joint_diversity_rad);
  bindOptional(st, 6, r.joint_diversity_std);
  bindOptional(st, 7, r.ee_diversity_m);
  bindOptional(st, 8, r.ee_diversity_std);
  st.bind(9, r.goal_reaching);
  st.bind(10, r.collision_free);
  st.bind(11, r.both_ok);
  st.bind(12, r.time_s);
  st.bind(13, r.details_json);
  st.run();
  return db.lastInsertId();
}

}  // namespace fmp::db
