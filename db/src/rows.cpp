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

}  // namespace fmp::db
