// Schema v1 of fmp databases and the migration runner; db/README.md documents every column.
#include "fmp/db/schema.h"

#include <string>

#include "fmp/core/error.h"
#include "fmp/db/database.h"

namespace fmp::db {
namespace {

// Conventions used below (see db/README.md):
// - every data row names the run that wrote it (run_id -> runs), the provenance rule;
// - times are ISO-8601 UTC text "YYYY-MM-DDTHH:MM:SS.sssZ";
// - an array column X is a little-endian blob with a JSON shape in X_shape; the CHECKs pin its
//   type, rank and byte count so a writer bug cannot store an undecodable array.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE runs (
  id            INTEGER PRIMARY KEY,
  kind          TEXT NOT NULL CHECK (kind <> ''),
  code_version  TEXT NOT NULL,
  seed          INTEGER,
  settings_json TEXT NOT NULL CHECK (json_valid(settings_json)),
  host          TEXT,
  started_at    TEXT NOT NULL,
  ended_at      TEXT,
  status        TEXT NOT NULL DEFAULT 'running'
                CHECK (status IN ('running', 'done', 'failed', 'interrupted')),
  note          TEXT
);

CREATE TABLE robots (
  id               INTEGER PRIMARY KEY,
  run_id           INTEGER NOT NULL REFERENCES runs(id),
  name             TEXT NOT NULL,
  urdf_path        TEXT NOT NULL,
  urdf_hash        TEXT NOT NULL,
  dof              INTEGER NOT NULL CHECK (dof > 0),
  joint_names_json TEXT NOT NULL
                   CHECK (json_valid(joint_names_json) AND json_type(joint_names_json) = 'array'
                          AND json_array_length(joint_names_json) = dof),
  base_link        TEXT NOT NULL,
  tip_link         TEXT NOT NULL,
  config_json      TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(config_json)),
  created_at       TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE specs (
  id         INTEGER PRIMARY KEY,
  run_id     INTEGER NOT NULL REFERENCES runs(id),
  name       TEXT NOT NULL,
  family     TEXT NOT NULL,
  split      TEXT NOT NULL CHECK (split IN ('train', 'val', 'heldout')),
  json       TEXT NOT NULL CHECK (json_valid(json)),
  hash       TEXT NOT NULL UNIQUE,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE scenes (
  id                  INTEGER PRIMARY KEY,
  run_id              INTEGER NOT NULL REFERENCES runs(id),
  spec_id             INTEGER REFERENCES specs(id),
  family              TEXT NOT NULL,
  seed                INTEGER,
  base_pose           BLOB NOT NULL CHECK (typeof(base_pose) = 'blob' AND length(base_pose) = 128),
  base_pose_shape     TEXT NOT NULL DEFAULT '[4,4]' CHECK (json(base_pose_shape) = '[4,4]'),
  obstacles_json      TEXT NOT NULL DEFAULT '[]' CHECK (json_valid(obstacles_json)),
  mesh_vertices       BLOB,
  mesh_vertices_shape TEXT,
  mesh_faces          BLOB,
  mesh_faces_shape    TEXT,
  points              BLOB,
  points_shape        TEXT,
  created_at          TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  CHECK ((mesh_vertices IS NULL) = (mesh_vertices_shape IS NULL)),
  CHECK (mesh_vertices IS NULL OR (typeof(mesh_vertices) = 'blob'
         AND json_valid(mesh_vertices_shape) AND json_array_length(mesh_vertices_shape) = 2
         AND json_extract(mesh_vertices_shape, '$[1]') = 3
         AND length(mesh_vertices) = 12 * json_extract(mesh_vertices_shape, '$[0]'))),
  CHECK ((mesh_faces IS NULL) = (mesh_faces_shape IS NULL)),
  CHECK (mesh_faces IS NULL OR (typeof(mesh_faces) = 'blob'
         AND json_valid(mesh_faces_shape) AND json_array_length(mesh_faces_shape) = 2
         AND json_extract(mesh_faces_shape, '$[1]') = 3
         AND length(mesh_faces) = 12 * json_extract(mesh_faces_shape, '$[0]'))),
  CHECK ((points IS NULL) = (points_shape IS NULL)),
  CHECK (points IS NULL OR (typeof(points) = 'blob'
         AND json_valid(points_shape) AND json_array_length(points_shape) = 2
         AND json_extract(points_shape, '$[1]') = 3
         AND length(points) = 12 * json_extract(points_shape, '$[0]')))
);

CREATE TABLE problems (
  id              INTEGER PRIMARY KEY,
  run_id          INTEGER NOT NULL REFERENCES runs(id),
  scene_id        INTEGER NOT NULL REFERENCES scenes(id),
  robot_id        INTEGER NOT NULL REFERENCES robots(id),
  family          TEXT NOT NULL,
  split           TEXT NOT NULL CHECK (split IN ('train', 'val', 'heldout')),
  seed            INTEGER,
  start           BLOB NOT NULL,
  start_shape     TEXT NOT NULL,
  goal            BLOB NOT NULL,
  goal_shape      TEXT NOT NULL,
  goal_pose       BLOB NOT NULL CHECK (typeof(goal_pose) = 'blob' AND length(goal_pose) = 128),
  goal_pose_shape TEXT NOT NULL DEFAULT '[4,4]' CHECK (json(goal_pose_shape) = '[4,4]'),
  target_region   TEXT,
  created_at      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  CHECK (typeof(start) = 'blob' AND json_valid(start_shape)
         AND json_array_length(start_shape) = 1
         AND length(start) = 8 * json_extract(start_shape, '$[0]')),
  CHECK (typeof(goal) = 'blob' AND json(goal_shape) = json(start_shape)
         AND length(goal) = length(start))
);

CREATE TABLE trajectories (
  id                INTEGER PRIMARY KEY,
  run_id            INTEGER NOT NULL REFERENCES runs(id),
  problem_id        INTEGER NOT NULL REFERENCES problems(id),
  planner           TEXT NOT NULL,
  status            TEXT NOT NULL,
  waypoints         BLOB,
  waypoints_shape   TEXT,
  time_s            REAL,
  length_rad        REAL,
  smoothness        REAL,
  jerk              REAL,
  solver_stats_json TEXT CHECK (solver_stats_json IS NULL OR json_valid(solver_stats_json)),
  seed              INTEGER,
  created_at        TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  CHECK ((waypoints IS NULL) = (waypoints_shape IS NULL)),
  CHECK (waypoints IS NULL OR (typeof(waypoints) = 'blob'
         AND json_valid(waypoints_shape) AND json_array_length(waypoints_shape) = 2
         AND length(waypoints) = 8 * json_extract(waypoints_shape, '$[0]')
                                   * json_extract(waypoints_shape, '$[1]')))
);

CREATE TABLE models (
  id                 INTEGER PRIMARY KEY,
  run_id             INTEGER NOT NULL REFERENCES runs(id),
  name               TEXT NOT NULL,
  path               TEXT NOT NULL,
  file_hash          TEXT,
  config_json        TEXT NOT NULL CHECK (json_valid(config_json)),
  normalization_json TEXT NOT NULL CHECK (json_valid(normalization_json)),
  stats_json         TEXT CHECK (stats_json IS NULL OR json_valid(stats_json)),
  dataset_hash       TEXT NOT NULL,
  created_at         TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE eval_runs (
  id            INTEGER PRIMARY KEY,
  run_id        INTEGER NOT NULL REFERENCES runs(id),
  suite_hash    TEXT NOT NULL,
  planner       TEXT NOT NULL,
  model_id      INTEGER REFERENCES models(id),
  settings_json TEXT NOT NULL CHECK (json_valid(settings_json)),
  started_at    TEXT NOT NULL,
  ended_at      TEXT
);

CREATE TABLE eval_results (
  id                 INTEGER PRIMARY KEY,
  eval_run_id        INTEGER NOT NULL REFERENCES eval_runs(id),
  problem_id         INTEGER NOT NULL REFERENCES problems(id),
  trajectory_id      INTEGER REFERENCES trajectories(id),
  status             TEXT NOT NULL,
  time_s             REAL,
  success_5cm        INTEGER NOT NULL CHECK (success_5cm IN (0, 1)),
  success_1cm        INTEGER NOT NULL CHECK (success_1cm IN (0, 1)),
  length_rad         REAL,
  smoothness         REAL,
  jerk               REAL,
  candidates_checked INTEGER CHECK (candidates_checked >= 0),
  min_clearance_m    REAL,
  details_json       TEXT CHECK (details_json IS NULL OR json_valid(details_json)),
  UNIQUE (eval_run_id, problem_id),
  CHECK (success_1cm <= success_5cm)
);

CREATE INDEX robots_by_urdf_hash ON robots(urdf_hash);
CREATE INDEX specs_by_family ON specs(family, split);
CREATE INDEX scenes_by_spec ON scenes(spec_id);
CREATE INDEX scenes_by_run ON scenes(run_id);
CREATE INDEX problems_by_scene ON problems(scene_id);
CREATE INDEX problems_by_split_family ON problems(split, family);
CREATE INDEX problems_by_run ON problems(run_id);
CREATE INDEX trajectories_by_problem ON trajectories(problem_id, planner);
CREATE INDEX trajectories_by_run ON trajectories(run_id);
CREATE INDEX eval_runs_by_run ON eval_runs(run_id);
CREATE INDEX eval_results_by_eval_run ON eval_results(eval_run_id);
CREATE INDEX eval_results_by_problem ON eval_results(problem_id);
)sql";

// v2: what the generator needs to resume jobs and explain its sampling.
constexpr const char* kSchemaV2 = R"sql(
ALTER TABLE scenes ADD COLUMN scene_index INTEGER;
ALTER TABLE scenes ADD COLUMN metadata_json TEXT NOT NULL DEFAULT '{}'
  CHECK (json_valid(metadata_json));
ALTER TABLE problems ADD COLUMN problem_index INTEGER;
ALTER TABLE problems ADD COLUMN start_kind TEXT;
CREATE INDEX scenes_by_spec_seed ON scenes(spec_id, seed);
)sql";

// v3: expert batch jobs — one trajectory per (problem, planner, expert settings), so a resumed
// job can never insert a duplicate.
constexpr const char* kSchemaV3 = R"sql(
ALTER TABLE trajectories ADD COLUMN config_hash TEXT;
ALTER TABLE trajectories ADD COLUMN attempts INTEGER;
CREATE UNIQUE INDEX trajectories_one_per_config ON trajectories(problem_id, planner, config_hash);
)sql";

// v4: the evaluator — held-out suites (immutable once made: triggers refuse changes to a suite,
// its member list and the problems and scenes it names), resumable eval runs (one per suite,
// planner label and settings hash), the run that wrote each result, and the diversity study.
constexpr const char* kSchemaV4 = R"sql(
CREATE TABLE suites (
  id            INTEGER PRIMARY KEY,
  run_id        INTEGER NOT NULL REFERENCES runs(id),
  name          TEXT NOT NULL CHECK (name <> ''),
  hash          TEXT NOT NULL,
  problem_count INTEGER NOT NULL CHECK (problem_count > 0),
  families_json TEXT NOT NULL CHECK (json_valid(families_json)),
  settings_json TEXT NOT NULL CHECK (json_valid(settings_json)),
  created_at    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE suite_problems (
  id         INTEGER PRIMARY KEY,
  suite_id   INTEGER NOT NULL REFERENCES suites(id),
  problem_id INTEGER NOT NULL REFERENCES problems(id),
  position   INTEGER NOT NULL CHECK (position >= 0),
  UNIQUE (suite_id, position),
  UNIQUE (suite_id, problem_id)
);

CREATE INDEX suites_by_hash ON suites(hash);
CREATE INDEX suite_problems_by_problem ON suite_problems(problem_id);

CREATE TRIGGER suites_immutable_update BEFORE UPDATE ON suites
BEGIN SELECT RAISE(ABORT, 'suites are immutable once made'); END;
CREATE TRIGGER suites_immutable_delete BEFORE DELETE ON suites
BEGIN SELECT RAISE(ABORT, 'suites are immutable once made'); END;
CREATE TRIGGER suite_problems_immutable_update BEFORE UPDATE ON suite_problems
BEGIN SELECT RAISE(ABORT, 'suite members are immutable once made'); END;
CREATE TRIGGER suite_problems_immutable_delete BEFORE DELETE ON suite_problems
BEGIN SELECT RAISE(ABORT, 'suite members are immutable once made'); END;
CREATE TRIGGER suite_problems_complete BEFORE INSERT ON suite_problems
WHEN (SELECT count(*) FROM suite_problems WHERE suite_id = NEW.suite_id)
     >= (SELECT problem_count FROM suites WHERE id = NEW.suite_id)
BEGIN SELECT RAISE(ABORT, 'suite is complete: no problem can be added'); END;
CREATE TRIGGER suite_problem_rows_immutable_update BEFORE UPDATE ON problems
WHEN EXISTS (SELECT 1 FROM suite_problems WHERE problem_id = OLD.id)
BEGIN SELECT RAISE(ABORT, 'problem belongs to a suite, which is immutable'); END;
CREATE TRIGGER suite_problem_rows_immutable_delete BEFORE DELETE ON problems
WHEN EXISTS (SELECT 1 FROM suite_problems WHERE problem_id = OLD.id)
BEGIN SELECT RAISE(ABORT, 'problem belongs to a suite, which is immutable'); END;
CREATE TRIGGER suite_scene_rows_immutable_update BEFORE UPDATE ON scenes
WHEN EXISTS (SELECT 1 FROM suite_problems sp JOIN problems p ON p.id = sp.problem_id
             WHERE p.scene_id = OLD.id)
BEGIN SELECT RAISE(ABORT, 'scene belongs to a suite, which is immutable'); END;
CREATE TRIGGER suite_scene_rows_immutable_delete BEFORE DELETE ON scenes
WHEN EXISTS (SELECT 1 FROM suite_problems sp JOIN problems p ON p.id = sp.problem_id
             WHERE p.scene_id = OLD.id)
BEGIN SELECT RAISE(ABORT, 'scene belongs to a suite, which is immutable'); END;

ALTER TABLE eval_runs ADD COLUMN suite_id INTEGER REFERENCES suites(id);
ALTER TABLE eval_runs ADD COLUMN config_hash TEXT;
ALTER TABLE eval_results ADD COLUMN run_id INTEGER REFERENCES runs(id);
CREATE UNIQUE INDEX eval_runs_one_per_config ON eval_runs(suite_id, planner, config_hash);

CREATE TABLE diversity_results (
  id                  INTEGER PRIMARY KEY,
  eval_run_id         INTEGER NOT NULL REFERENCES eval_runs(id),
  problem_id          INTEGER NOT NULL REFERENCES problems(id),
  run_id              INTEGER REFERENCES runs(id),
  candidates          INTEGER NOT NULL CHECK (candidates > 0),
  joint_diversity_rad REAL,
  joint_diversity_std REAL,
  ee_diversity_m      REAL,
  ee_diversity_std    REAL,
  goal_reaching       INTEGER NOT NULL CHECK (goal_reaching >= 0),
  collision_free      INTEGER NOT NULL CHECK (collision_free >= 0),
  both_ok             INTEGER NOT NULL CHECK (both_ok >= 0),
  time_s              REAL,
  details_json        TEXT CHECK (details_json IS NULL OR json_valid(details_json)),
  UNIQUE (eval_run_id, problem_id)
);
)sql";

// v5: path sanity and clearance where collisions are checked (evaluator fidelity).
constexpr const char* kSchemaV5 = R"sql(
ALTER TABLE eval_results ADD COLUMN min_self_clearance_m REAL;
ALTER TABLE eval_results ADD COLUMN max_step_rad REAL;
ALTER TABLE eval_results ADD COLUMN waypoints INTEGER CHECK (waypoints IS NULL OR waypoints >= 1);
ALTER TABLE eval_results ADD COLUMN goal_distance_rad REAL;
)sql";

// v6: the process that runs a run, so `fmp db runs --end-stale` can tell a dead one.
constexpr const char* kSchemaV6 = R"sql(
ALTER TABLE runs ADD COLUMN pid INTEGER;
)sql";

// v7: a robots row carries the robot itself (URDF text, its config, its mesh files' hashes), so
// a suite or shard is evaluated without giving the robot again.
constexpr const char* kSchemaV7 = R"sql(
ALTER TABLE robots ADD COLUMN urdf_text TEXT;
ALTER TABLE robots ADD COLUMN config_text TEXT;
ALTER TABLE robots ADD COLUMN meshes_json TEXT CHECK (meshes_json IS NULL OR json_valid(meshes_json));
)sql";

// v8: views for the questions users ask of a results or dataset file (db/README.md). They
// hold no data, so the step loses nothing; `fmp report` reads its Table I from v_table1.
constexpr const char* kSchemaV8 = R"sql(
CREATE VIEW v_results AS
SELECT r.id AS result_id, r.eval_run_id, e.planner, e.suite_hash, p.family, r.problem_id,
       CAST(json_extract(e.settings_json, '$.candidates') AS INTEGER) AS n,
       json_extract(e.settings_json, '$.model.name') AS model,
       r.status, r.time_s AS t_s, r.success_5cm AS sr, r.success_1cm AS sr_strict,
       r.length_rad AS c_rad, r.smoothness AS s, r.jerk AS j, r.min_clearance_m AS clearance_m,
       r.candidates_checked, r.trajectory_id, e.config_hash, e.settings_json
FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id JOIN problems p ON p.id = r.problem_id;

CREATE VIEW v_table1 AS
WITH rows AS (
  SELECT eval_run_id, planner, suite_hash, family, status, t_s, sr, sr_strict, c_rad, s, j FROM v_results
  UNION ALL
  SELECT eval_run_id, planner, suite_hash, 'all', status, t_s, sr, sr_strict, c_rad, s, j FROM v_results),
metrics AS (
  SELECT eval_run_id, planner, suite_hash, family, count(*) AS tasks,
         count(CASE WHEN status <> 'error' THEN t_s END) AS t_n,
         avg(CASE WHEN status <> 'error' THEN t_s END) AS t_mean,
         avg(CASE WHEN status <> 'error' THEN t_s * t_s END) AS t_sq,
         count(sr) AS sr_n, 100.0 * avg(sr) AS sr_pct, 100.0 * avg(sr_strict) AS sr_strict_pct,
         count(CASE WHEN status = 'success' THEN c_rad END) AS c_n,
         avg(CASE WHEN status = 'success' THEN c_rad END) AS c_mean,
         avg(CASE WHEN status = 'success' THEN c_rad * c_rad END) AS c_sq,
         count(CASE WHEN status = 'success' THEN s END) AS s_n,
         avg(CASE WHEN status = 'success' THEN s END) AS s_mean,
         avg(CASE WHEN status = 'success' THEN s * s END) AS s_sq,
         count(CASE WHEN status = 'success' THEN j END) AS j_n,
         avg(CASE WHEN status = 'success' THEN j END) AS j_mean,
         avg(CASE WHEN status = 'success' THEN j * j END) AS j_sq
  FROM rows GROUP BY eval_run_id, planner, suite_hash, family)
SELECT eval_run_id, planner, suite_hash, family, tasks, sr_n, sr_pct, sr_strict_pct,
       t_n, t_mean, sqrt(max(0.0, t_sq - t_mean * t_mean)) AS t_std,
       c_n, c_mean, sqrt(max(0.0, c_sq - c_mean * c_mean)) AS c_std,
       s_n, s_mean, sqrt(max(0.0, s_sq - s_mean * s_mean)) AS s_std,
       j_n, j_mean, sqrt(max(0.0, j_sq - j_mean * j_mean)) AS j_std
FROM metrics;

CREATE VIEW v_expert AS
SELECT t.problem_id, p.family, p.split, t.id AS trajectory_id, t.status,
       json_extract(t.solver_stats_json, '$.source') AS source, t.attempts,
       t.time_s, json_extract(t.solver_stats_json, '$.plan_s') AS plan_s,
       json_extract(t.solver_stats_json, '$.optimize_s') AS optimize_s,
       json_extract(t.solver_stats_json, '$.ipopt_iterations') AS ipopt_iterations,
       t.length_rad AS c_rad, t.smoothness AS s, t.jerk AS j,
       json_extract(t.solver_stats_json, '$.detail') AS detail, t.config_hash
FROM trajectories t JOIN problems p ON p.id = t.problem_id WHERE t.planner = 'expert';

CREATE VIEW v_dataset AS
SELECT p.family, p.split, count(DISTINCT p.scene_id) AS scenes, count(*) AS problems,
       coalesce(sum(tc.verified), 0) AS trajectories
FROM problems p
LEFT JOIN (SELECT problem_id, count(*) AS verified FROM trajectories WHERE planner = 'expert' AND status = 'success'
           GROUP BY problem_id) tc ON tc.problem_id = p.id
GROUP BY p.family, p.split;
)sql";

// v9: every stored hash in the one spelling of fmp::contentHash, "fnv1a64:<16 hex digits>".
// Before it, URDF, spec, expert-settings, model-file and dataset hashes were stored as the bare
// digits; exactly those values (16 lowercase hex digits) get the prefix in place, so rows keep
// matching what this build computes (expert resume, robot and spec de-duplication, the mesh
// check). Runs' settings records (runs.settings_json, eval_runs.settings_json) stay as written:
// they record what a run was given, and a shard's merge identity is computed over its runs rows;
// code that reads a hash from them reads either spelling (fmp::canonicalHash).
constexpr const char* kSchemaV9 = R"sql(
UPDATE robots SET urdf_hash = 'fnv1a64:' || urdf_hash
  WHERE length(urdf_hash) = 16 AND urdf_hash NOT GLOB '*[^0-9a-f]*';
UPDATE robots SET meshes_json = (
    SELECT json_group_array(
             CASE WHEN m.type = 'object' AND json_type(m.value, '$.hash') = 'text'
                       AND length(json_extract(m.value, '$.hash')) = 16
                       AND json_extract(m.value, '$.hash') NOT GLOB '*[^0-9a-f]*'
                  THEN json_set(m.value, '$.hash', 'fnv1a64:' || json_extract(m.value, '$.hash'))
                  ELSE json(m.value) END)
    FROM (SELECT key, type, value FROM json_each(robots.meshes_json) ORDER BY key) m)
  WHERE json_type(meshes_json) = 'array'
    AND NOT EXISTS (SELECT 1 FROM json_each(robots.meshes_json) WHERE type <> 'object')
    AND EXISTS (SELECT 1 FROM json_each(robots.meshes_json) e
                WHERE json_type(e.value, '$.hash') = 'text'
                  AND length(json_extract(e.value, '$.hash')) = 16
                  AND json_extract(e.value, '$.hash') NOT GLOB '*[^0-9a-f]*');
UPDATE specs SET hash = 'fnv1a64:' || hash
  WHERE length(hash) = 16 AND hash NOT GLOB '*[^0-9a-f]*';
UPDATE trajectories SET config_hash = 'fnv1a64:' || config_hash
  WHERE length(config_hash) = 16 AND config_hash NOT GLOB '*[^0-9a-f]*';
UPDATE models SET file_hash = 'fnv1a64:' || file_hash
  WHERE length(file_hash) = 16 AND file_hash NOT GLOB '*[^0-9a-f]*';
UPDATE models SET dataset_hash = 'fnv1a64:' || dataset_hash
  WHERE length(dataset_hash) = 16 AND dataset_hash NOT GLOB '*[^0-9a-f]*';
)sql";

}  // namespace

const std::vector<Migration>& migrations() {
  // Append new steps here; never edit a step that has shipped (existing files already ran it).
  static const std::vector<Migration> kMigrations = {
      {1, kSchemaV1}, {2, kSchemaV2}, {3, kSchemaV3}, {4, kSchemaV4}, {5, kSchemaV5},
      {6, kSchemaV6}, {7, kSchemaV7}, {8, kSchemaV8}, {9, kSchemaV9},
  };
  return kMigrations;
}

void migrate(Database& db) {
  if (migrations().back().version != kSchemaVersion) {
    throw Error("fmp::db: the last migration is version " +
                std::to_string(migrations().back().version) + " but kSchemaVersion is " +
                std::to_string(kSchemaVersion));
  }
  migrate(db, migrations());
}

void migrate(Database& db, const std::vector<Migration>& steps) {
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].version != static_cast<int>(i) + 1) {
      throw Error("fmp::db: migration #" + std::to_string(i) + " has version " +
                  std::to_string(steps[i].version) + ", expected " + std::to_string(i + 1));
    }
  }
  const int target = steps.empty() ? 0 : steps.back().version;
  const auto check = [&](int current) {
    if (current > target) {
      throw Error(db.path() + ": schema version " + std::to_string(current) +
                  " is newer than this fmp build supports (" + std::to_string(target) +
                  "); upgrade fmp");
    }
    if (current < target && db.readOnly()) {
      throw Error(db.path() + ": schema version " + std::to_string(current) +
                  " needs migrating to " + std::to_string(target) +
                  " but the database is open read-only");
    }
  };
  int current = db.schemaVersion();
  check(current);
  if (current == target) return;

  Transaction transaction(db);
  current = db.schemaVersion();  // another process may have migrated while we waited
  check(current);
  if (current == target) return;
  for (const Migration& step : steps) {
    if (step.version <= current) continue;
    try {
      db.exec(step.sql);
    } catch (const Error& e) {
      throw Error(db.path() + ": migration to schema version " + std::to_string(step.version) +
                  " failed, the file stays at version " + std::to_string(current) + ": " +
                  e.what());
    }
  }
  // PRAGMAs take no parameters; both values are integers this code controls.
  db.exec("PRAGMA user_version = " + std::to_string(target));
  db.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
  transaction.commit();
}

}  // namespace fmp::db
