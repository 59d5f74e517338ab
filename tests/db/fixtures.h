// Shared by the db tests: minimal rows of the pipeline tables (and tests/common/fixtures.h).
#pragma once

#include <string>

#include "common/fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"

namespace fmp::db::test {

using fmp::test::errorMessage;
using fmp::test::hasSubstr;
using fmp::test::TempDir;

/// Inserts a runs row (kind "test") and returns its id.
inline int64_t insertRun(Database& db) {
  db.exec(
      "INSERT INTO runs (kind, code_version, settings_json, started_at) "
      "VALUES ('test', 'test', '{}', '2024-01-01T00:00:00.000Z')");
  return db.lastInsertId();
}

/// Inserts a 2-DoF robot written by `run_id` and returns its id.
inline int64_t insertRobot(Database& db, int64_t run_id) {
  Statement insert = db.prepare(
      "INSERT INTO robots (run_id, name, urdf_path, urdf_hash, dof, joint_names_json, base_link, "
      "tip_link) VALUES (?1, 'arm', 'robots/arm.urdf', 'sha256:00', 2, '[\"j1\",\"j2\"]', 'base', "
      "'tip')");
  insert.bind(1, run_id);
  insert.run();
  return db.lastInsertId();
}

/// Inserts a scene (identity base pose, no geometry) written by `run_id`; returns its id.
inline int64_t insertScene(Database& db, int64_t run_id) {
  Statement insert = db.prepare(
      "INSERT INTO scenes (run_id, family, seed, base_pose, base_pose_shape) "
      "VALUES (?1, 'tabletop', 1, ?2, ?3)");
  insert.bind(1, run_id);
  bindArray(insert, 2, 3, encodePose(Eigen::Isometry3d::Identity()));
  insert.run();
  return db.lastInsertId();
}

/// Inserts a 2-DoF problem; throws fmp::Error when a referenced row is missing (foreign keys).
inline int64_t insertProblem(Database& db, int64_t run_id, int64_t scene_id, int64_t robot_id) {
  Statement insert = db.prepare(
      "INSERT INTO problems (run_id, scene_id, robot_id, family, split, seed, start, start_shape, "
      "goal, goal_shape, goal_pose, goal_pose_shape) "
      "VALUES (?1, ?2, ?3, 'tabletop', 'train', 5, ?4, ?5, ?6, ?7, ?8, ?9)");
  insert.bind(1, run_id);
  insert.bind(2, scene_id);
  insert.bind(3, robot_id);
  bindArray(insert, 4, 5, encodeF64Vector(Eigen::Vector2d(0.0, 0.5)));
  bindArray(insert, 6, 7, encodeF64Vector(Eigen::Vector2d(1.0, -0.5)));
  bindArray(insert, 8, 9, encodePose(Eigen::Isometry3d::Identity()));
  insert.run();
  return db.lastInsertId();
}

/// Value of a one-row, one-column integer query.
inline int64_t queryInt(Database& db, const std::string& sql) {
  Statement statement = db.prepare(sql);
  if (!statement.step()) throw Error("no row from " + sql);
  return statement.columnInt64(0);
}

/// Value of a one-row, one-column text query.
inline std::string queryText(Database& db, const std::string& sql) {
  Statement statement = db.prepare(sql);
  if (!statement.step()) throw Error("no row from " + sql);
  return statement.columnText(0);
}

}  // namespace fmp::db::test
