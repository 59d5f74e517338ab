// Tests of the fmp schema: migrations from empty files, atomic failure, v1 constraints.
#include "fmp/db/schema.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <map>
#include <set>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"

namespace fmp::db {
namespace {

using test::errorMessage;
using test::hasSubstr;
using test::queryInt;
using test::TempDir;

std::set<std::string> namesOf(Database& db, const std::string& type) {
  Statement statement =
      db.prepare("SELECT name FROM sqlite_master WHERE type = ?1 AND name NOT LIKE 'sqlite_%'");
  statement.bind(1, type);
  std::set<std::string> names;
  while (statement.step()) names.insert(statement.columnText(0));
  return names;
}

const std::set<std::string> kV1Tables = {"runs",   "robots",    "specs",
                                         "scenes", "problems",  "trajectories",
                                         "models", "eval_runs", "eval_results"};
// Tables after every migration (v4 adds the evaluator's suites and diversity study).
const std::set<std::string> kAllTables = {
    "runs",   "robots",    "specs",        "scenes", "problems",       "trajectories",
    "models", "eval_runs", "eval_results", "suites", "suite_problems", "diversity_results"};

TEST(SchemaTest, MigrationsAreNumberedWithoutGapsUpToTheSchemaVersion) {
  ASSERT_FALSE(migrations().empty());
  for (size_t i = 0; i < migrations().size(); ++i) {
    EXPECT_EQ(migrations()[i].version, static_cast<int>(i) + 1);
  }
  EXPECT_EQ(migrations().back().version, kSchemaVersion);
  EXPECT_EQ(kApplicationId, 0x464D5031);
}

TEST(SchemaTest, MigrationFromEmptyFileCreatesAllTables) {
  TempDir dir;
  // A zero-byte file and an SQLite file at version 0 with no tables are both "new".
  const std::string zero = dir.file("zero.db");
  std::ofstream(zero).close();
  const std::string blank = dir.file("blank.db");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(blank.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, "CREATE TABLE t (a); DROP TABLE t;", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  for (const std::string& path : {zero, blank}) {
    SCOPED_TRACE(path);
    Database dut = Database::open(path);
    EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
    EXPECT_EQ(queryInt(dut, "PRAGMA application_id"), kApplicationId);
    EXPECT_EQ(namesOf(dut, "table"), kAllTables);
    const std::set<std::string> indexes = namesOf(dut, "index");
    for (const char* index : {"problems_by_scene", "trajectories_by_problem",
                              "eval_results_by_eval_run", "scenes_by_spec"}) {
      EXPECT_EQ(indexes.count(index), 1u) << index;
    }
    for (const std::string& table : kAllTables) {
      EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM " + table), 0) << table;
    }
  }
}

TEST(SchemaTest, FailedMigrationLeavesTheOldVersion) {
  TempDir dir;
  Database dut = Database::open(dir.file("a.db"));
  std::vector<Migration> steps = migrations();
  const int next = kSchemaVersion + 1;
  steps.push_back({next, "CREATE TABLE extra (a); INSERT INTO no_such_table VALUES (1);"});
  const std::string message = errorMessage([&] { migrate(dut, steps); });
  EXPECT_TRUE(hasSubstr(message, "migration to schema version " + std::to_string(next) +
                                     " failed, the file stays at version " +
                                     std::to_string(kSchemaVersion)));
  EXPECT_TRUE(hasSubstr(message, "no such table: no_such_table"));
  EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(namesOf(dut, "table"), kAllTables);  // `extra` was rolled back
  EXPECT_FALSE(dut.inTransaction());
}

TEST(SchemaTest, AppendedMigrationUpgradesAndOlderBuildsRefuseTheResult) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  {
    Database dut = Database::open(path);
    std::vector<Migration> steps = migrations();
    steps.push_back({kSchemaVersion + 1, "ALTER TABLE runs ADD COLUMN slurm_job TEXT;"});
    migrate(dut, steps);
    EXPECT_EQ(dut.schemaVersion(), kSchemaVersion + 1);
    dut.exec(
        "INSERT INTO runs (kind, code_version, settings_json, started_at, slurm_job) "
        "VALUES ('generate', 'v', '{}', 't', '123_4')");
    migrate(dut, steps);  // nothing left to do
    EXPECT_EQ(dut.schemaVersion(), kSchemaVersion + 1);
  }
  EXPECT_EQ(errorMessage([&] { Database::open(path); }),
            path + ": schema version " + std::to_string(kSchemaVersion + 1) +
                " is newer than this fmp build supports (" + std::to_string(kSchemaVersion) +
                "); upgrade fmp");
}

TEST(SchemaTest, MigrationListsWithGapsAreRejected) {
  TempDir dir;
  Database dut = Database::open(dir.file("a.db"));
  const std::vector<Migration> steps = {{1, "SELECT 1;"}, {3, "SELECT 1;"}};
  EXPECT_TRUE(hasSubstr(errorMessage([&] { migrate(dut, steps); }),
                        "migration #1 has version 3, expected 2"));
}

TEST(SchemaTest, ReadOnlyDatabaseIsNotMigrated) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  { Database::open(path); }
  Database dut = Database::open(path, OpenMode::ReadOnly);
  std::vector<Migration> steps = migrations();
  steps.push_back({kSchemaVersion + 1, "CREATE TABLE extra (a);"});
  EXPECT_TRUE(hasSubstr(errorMessage([&] { migrate(dut, steps); }), "open read-only"));
  EXPECT_NO_THROW(migrate(dut));  // already current: nothing to write
}

TEST(SchemaTest, VersionOneFileIsMigratedKeepingItsRows) {
  TempDir dir;
  const std::string path = dir.file("old.db");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    const std::string sql =
        std::string(migrations()[0].sql) +
        "PRAGMA user_version = 1; PRAGMA application_id = " + std::to_string(kApplicationId) +
        "; INSERT INTO runs (kind, code_version, settings_json, started_at) "
        "VALUES ('generate', 'old', '{}', 't');";
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  Database dut = Database::open(path);
  EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs WHERE code_version = 'old'"), 1);
  // v2 columns exist after the migration.
  EXPECT_EQ(queryInt(dut,
                     "SELECT count(*) FROM pragma_table_info('scenes') WHERE name IN "
                     "('scene_index', 'metadata_json')"),
            2);
  EXPECT_EQ(queryInt(dut,
                     "SELECT count(*) FROM pragma_table_info('problems') WHERE name IN "
                     "('problem_index', 'start_kind')"),
            2);
}

TEST(SchemaTest, VersionThreeFileGainsSuitesAndTheyAreImmutable) {
  TempDir dir;
  const std::string path = dir.file("v3.db");
  {
    // A file as a v3 build left it, with an eval run in it.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    std::string sql;
    for (const Migration& m : migrations()) {
      if (m.version <= 3) sql += m.sql;
    }
    sql += "PRAGMA user_version = 3; PRAGMA application_id = " + std::to_string(kApplicationId) +
           "; INSERT INTO runs (kind, code_version, settings_json, started_at) VALUES ('eval', "
           "'v3', '{}', 't');"
           "INSERT INTO eval_runs (run_id, suite_hash, planner, settings_json, started_at) VALUES "
           "(1, 'h', 'rrtc', '{}', 't');";
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  Database dut = Database::open(path);
  EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(namesOf(dut, "table"), kAllTables);
  EXPECT_EQ(queryInt(dut,
                     "SELECT count(*) FROM eval_runs WHERE planner = 'rrtc' AND suite_id IS NULL "
                     "AND config_hash IS NULL"),
            1);
  EXPECT_EQ(
      queryInt(dut, "SELECT count(*) FROM pragma_table_info('eval_results') WHERE name = 'run_id'"),
      1);

  const int64_t run = test::insertRun(dut);
  const int64_t robot = test::insertRobot(dut, run);
  const int64_t scene = test::insertScene(dut, run);
  const int64_t member = test::insertProblem(dut, run, scene, robot);
  const int64_t other_scene = test::insertScene(dut, run);
  const int64_t outsider = test::insertProblem(dut, run, other_scene, robot);
  dut.exec(
      "INSERT INTO suites (run_id, name, hash, problem_count, families_json, settings_json) VALUES "
      "(" +
      std::to_string(run) + ", 's', 'fnv1a64:0', 1, '{}', '{}')");
  const int64_t suite = dut.lastInsertId();
  dut.exec("INSERT INTO suite_problems (suite_id, problem_id, position) VALUES (" +
           std::to_string(suite) + ", " + std::to_string(member) + ", 0)");
  const std::string id = std::to_string(member);
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { dut.exec("UPDATE problems SET seed = 9 WHERE id = " + id); }),
                "problem belongs to a suite, which is immutable"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { dut.exec("DELETE FROM problems WHERE id = " + id); }),
                        "immutable"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          dut.exec("UPDATE scenes SET family = 'x' WHERE id = " +
                                   std::to_string(scene));
                        }),
                        "scene belongs to a suite"));
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { dut.exec("DELETE FROM suite_problems"); }), "immutable"));
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { dut.exec("UPDATE suites SET hash = 'x'"); }), "immutable"));
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] {
                  dut.exec("INSERT INTO suite_problems (suite_id, problem_id, position) VALUES (" +
                           std::to_string(suite) + ", " + std::to_string(outsider) + ", 1)");
                }),
                "suite is complete"));
  // Rows outside every suite stay editable.
  EXPECT_NO_THROW(dut.exec("UPDATE problems SET seed = 9 WHERE id = " + std::to_string(outsider)));
  EXPECT_NO_THROW(
      dut.exec("UPDATE scenes SET family = 'box' WHERE id = " + std::to_string(other_scene)));
}

/// Every row of `table` as text, in rowid order, over the given columns (the old file's).
std::string tableText(sqlite3* raw, const std::string& table, const std::string& columns) {
  std::string text;
  sqlite3_stmt* st = nullptr;
  // quote() takes one argument: join the columns with || ',' || quote(...).
  std::string joined;
  size_t start = 0;
  while (start <= columns.size()) {
    const size_t comma = columns.find(',', start);
    const std::string c =
        columns.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    joined += (joined.empty() ? "" : " || ',' || ") + std::string("quote(") + c + ")";
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  const std::string q = "SELECT " + joined + " FROM " + table + " ORDER BY rowid";
  EXPECT_EQ(sqlite3_prepare_v2(raw, q.c_str(), -1, &st, nullptr), SQLITE_OK)
      << q << ": " << sqlite3_errmsg(raw);
  while (sqlite3_step(st) == SQLITE_ROW)
    text += std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0))) + "\n";
  sqlite3_finalize(st);
  return text;
}

std::string columnsOf(sqlite3* raw, const std::string& table) {
  std::string columns;
  sqlite3_stmt* st = nullptr;
  const std::string q = "SELECT name FROM pragma_table_info('" + table + "') ORDER BY cid";
  EXPECT_EQ(sqlite3_prepare_v2(raw, q.c_str(), -1, &st, nullptr), SQLITE_OK);
  while (sqlite3_step(st) == SQLITE_ROW)
    columns += (columns.empty() ? "" : ",") +
               std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)));
  sqlite3_finalize(st);
  return columns;
}

TEST(SchemaTest, VersionFourResultsFileKeepsEveryRowAndGainsTheViews) {
  TempDir dir;
  const std::string path = dir.file("v4.db");
  // A results file as a v4 build left it: two held-out problems, an expert trajectory, one eval
  // run with a success and a collision.
  std::map<std::string, std::string> before;
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    std::string sql;
    for (const Migration& m : migrations()) {
      if (m.version <= 4) sql += m.sql;
    }
    sql += "PRAGMA user_version = 4; PRAGMA application_id = " + std::to_string(kApplicationId) +
           ";"
           "INSERT INTO runs (kind, code_version, settings_json, started_at) VALUES ('eval', 'v4', "
           "'{}', 't');"
           "INSERT INTO robots (run_id, name, urdf_path, urdf_hash, dof, joint_names_json, "
           "base_link, tip_link) "
           "  VALUES (1, 'arm', 'arm.urdf', 'sha256:00', 2, '[\"j1\",\"j2\"]', 'base', 'tip');"
           "INSERT INTO scenes (run_id, family, seed, base_pose) VALUES (1, 'shelf', 1, "
           "zeroblob(128));"
           "INSERT INTO problems (run_id, scene_id, robot_id, family, split, start, start_shape, "
           "goal, goal_shape, goal_pose) "
           "  VALUES (1, 1, 1, 'shelf', 'heldout', x'00000000000000000000000000000040', '[2]', "
           "zeroblob(16), '[2]', zeroblob(128)),"
           "         (1, 1, 1, 'shelf', 'heldout', zeroblob(16), '[2]', zeroblob(16), '[2]', "
           "zeroblob(128));"
           "INSERT INTO trajectories (run_id, problem_id, planner, status, time_s, length_rad, "
           "smoothness, jerk, solver_stats_json, attempts) "
           "  VALUES (1, 1, 'expert', 'success', 0.5, 2.0, 0.001, 0.002, "
           "'{\"source\":\"optimizer\",\"plan_s\":0.1}', 1);"
           "INSERT INTO eval_runs (run_id, suite_hash, planner, settings_json, started_at) VALUES "
           "(1, 'h', 'fmp-100', '{\"candidates\":100,\"model\":{\"name\":\"m\"}}', 't');"
           "INSERT INTO eval_results (eval_run_id, problem_id, status, time_s, success_5cm, "
           "success_1cm, length_rad, smoothness, jerk) "
           "  VALUES (1, 1, 'success', 0.2, 1, 1, 3.0, 0.01, 0.02), (1, 2, 'collision', 0.4, 0, 0, "
           "5.0, 0.03, 0.04);";
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(raw);
    for (const std::string& t : kAllTables)
      before[t] = columnsOf(raw, t) + "\n" + tableText(raw, t, columnsOf(raw, t));
    sqlite3_close(raw);
  }
  {
    Database dut = Database::open(path);
    EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
    EXPECT_EQ(namesOf(dut, "view"),
              (std::set<std::string>{"v_dataset", "v_expert", "v_results", "v_table1"}));
  }
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    for (const std::string& t : kAllTables) {
      const std::string old_columns = before[t].substr(0, before[t].find('\n'));
      EXPECT_EQ(old_columns + "\n" + tableText(raw, t, old_columns), before[t]) << t;
    }
    sqlite3_close(raw);
  }
  Database dut = Database::open(path, OpenMode::ReadOnly);
  // One row per task, with the run's planner, N and model.
  EXPECT_EQ(queryInt(dut,
                     "SELECT count(*) FROM v_results WHERE planner = 'fmp-100' AND n = 100 AND "
                     "model = 'm' AND family = 'shelf'"),
            2);
  // Table I: SR over both tasks, C, S and J over the success only, T over both.
  Statement t1 = dut.prepare(
      "SELECT tasks, sr_pct, t_n, t_mean, t_std, c_n, c_mean, c_std FROM v_table1 WHERE family = "
      "'all'");
  ASSERT_TRUE(t1.step());
  EXPECT_EQ(t1.columnInt64(0), 2);
  EXPECT_DOUBLE_EQ(t1.columnDouble(1), 50.0);
  EXPECT_EQ(t1.columnInt64(2), 2);
  EXPECT_NEAR(t1.columnDouble(3), 0.3, 1e-12);
  EXPECT_NEAR(t1.columnDouble(4), 0.1, 1e-9);
  EXPECT_EQ(t1.columnInt64(5), 1);
  EXPECT_DOUBLE_EQ(t1.columnDouble(6), 3.0);
  EXPECT_NEAR(t1.columnDouble(7), 0.0, 1e-9);
  EXPECT_FALSE(t1.step());
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM v_table1"), 2);  // shelf and all
  // The expert's problem, and the dataset counts.
  EXPECT_EQ(queryInt(dut,
                     "SELECT count(*) FROM v_expert WHERE problem_id = 1 AND source = 'optimizer' "
                     "AND attempts = 1 AND s = 0.001"),
            1);
  EXPECT_EQ(queryInt(dut,
                     "SELECT scenes * 100 + problems * 10 + trajectories FROM v_dataset WHERE "
                     "family = 'shelf' AND split = 'heldout'"),
            121);
  // fmp_array on the migrated rows: start of problem 1 is (0, 2).
  Statement a = dut.prepare("SELECT fmp_array(start, start_shape) FROM problems WHERE id = 1");
  ASSERT_TRUE(a.step());
  EXPECT_EQ(a.columnText(0), "[0.0,2.0]");
}

TEST(SchemaTest, VersionNinePrefixesTheBareHashesOfOlderFilesAndNothingElse) {
  TempDir dir;
  const std::string path = dir.file("v8.db");
  const std::string bare = "0123456789abcdef", other = "fedcba9876543210";
  const std::string run_settings =
      "{\"spec_hash\":\"" + bare + "\",\"urdf_hash\":\"" + bare + "\"}";
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    std::string sql;
    for (const Migration& m : migrations()) {
      if (m.version <= 8) sql += m.sql;
    }
    sql += "PRAGMA user_version = 8; PRAGMA application_id = " + std::to_string(kApplicationId) +
           ";"
           "INSERT INTO runs (kind, code_version, settings_json, started_at) VALUES ('generate', "
           "'v8', '" +
           run_settings +
           "', 't');"
           "INSERT INTO robots (run_id, name, urdf_path, urdf_hash, dof, joint_names_json, "
           "base_link, tip_link, meshes_json) VALUES "
           "(1, 'a', 'a.urdf', '" +
           bare +
           "', 1, '[\"j\"]', 'b', 't', "
           "'[{\"link\":\"l1\",\"path\":\"m1.stl\",\"hash\":\"" +
           bare +
           "\"},"
           "{\"link\":\"l2\",\"path\":\"m2.stl\",\"hash\":\"sha256:00\"},"
           "{\"link\":\"l3\",\"path\":\"m3.stl\",\"hash\":\"" +
           other +
           "\"}]'),"
           "(1, 'b', 'b.urdf', 'fnv1a64:" +
           other +
           "', 1, '[\"j\"]', 'b', 't', '[]'),"
           "(1, 'c', 'c.urdf', 'sha256:00', 1, '[\"j\"]', 'b', 't', NULL);"
           "INSERT INTO specs (run_id, name, family, split, json, hash) VALUES "
           "(1, 's', 's', 'train', '{}', '" +
           bare +
           "'), (1, 't', 't', 'train', '{}', 'ABCDEF0123456789');"
           "INSERT INTO scenes (run_id, family, seed, base_pose) VALUES (1, 's', 1, zeroblob(128));"
           "INSERT INTO problems (run_id, scene_id, robot_id, family, split, start, start_shape, "
           "goal, goal_shape, goal_pose) VALUES (1, 1, 1, 's', 'train', zeroblob(8), '[1]', "
           "zeroblob(8), '[1]', zeroblob(128));"
           "INSERT INTO trajectories (run_id, problem_id, planner, status, config_hash) VALUES "
           "(1, 1, 'expert', 'failed', '" +
           bare +
           "'), (1, 1, 'rrtc', 'failed', NULL),"
           "(1, 1, 'fmp-10', 'failed', 'fnv1a64:" +
           other +
           "');"
           "INSERT INTO models (run_id, name, path, file_hash, config_json, normalization_json, "
           "dataset_hash) VALUES (1, 'm', 'm.pt', '" +
           bare + "', '{}', '{}', '" + other +
           "'),"
           "(1, 'n', 'n.pt', NULL, '{}', '{}', 'unknown');";
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(raw);
    sqlite3_close(raw);
  }
  Database dut = Database::open(path);
  EXPECT_EQ(dut.schemaVersion(), 9);
  const auto column = [&](const std::string& sql) {
    std::string out;
    Statement st = dut.prepare(sql);
    while (st.step())
      out += (st.columnType(0) == ColumnType::Null ? "NULL" : st.columnText(0)) + "|";
    return out;
  };
  const std::string p = "fnv1a64:";
  EXPECT_EQ(column("SELECT urdf_hash FROM robots ORDER BY id"),
            p + bare + "|" + p + other + "|sha256:00|");
  // Each mesh's hash, in order, every other field kept.
  EXPECT_EQ(column("SELECT meshes_json FROM robots ORDER BY id"),
            "[{\"link\":\"l1\",\"path\":\"m1.stl\",\"hash\":\"" + p + bare +
                "\"},{\"link\":\"l2\",\"path\":\"m2.stl\",\"hash\":\"sha256:00\"},"
                "{\"link\":\"l3\",\"path\":\"m3.stl\",\"hash\":\"" +
                p + other + "\"}]|[]|NULL|");
  EXPECT_EQ(column("SELECT hash FROM specs ORDER BY id"), p + bare + "|ABCDEF0123456789|");
  EXPECT_EQ(column("SELECT config_hash FROM trajectories ORDER BY id"),
            p + bare + "|NULL|" + p + other + "|");
  EXPECT_EQ(column("SELECT file_hash || ' ' || dataset_hash FROM models WHERE id = 1"),
            p + bare + " " + p + other + "|");
  EXPECT_EQ(
      column("SELECT coalesce(file_hash, 'NULL') || ' ' || dataset_hash FROM models WHERE id = 2"),
      "NULL unknown|");
  // A run's settings record stays as written (it is a record, and merge identity reads it).
  EXPECT_EQ(column("SELECT settings_json FROM runs"), run_settings + "|");
}

class SchemaV1Test : public ::testing::Test {
 protected:
  TempDir dir_;
  Database db_ = Database::open(dir_.file("v1.db"));
  int64_t run_ = test::insertRun(db_);
  int64_t robot_ = test::insertRobot(db_, run_);
  int64_t scene_ = test::insertScene(db_, run_);
  int64_t problem_ = test::insertProblem(db_, run_, scene_, robot_);
};

TEST_F(SchemaV1Test, SplitMustBeTrainValOrHeldout) {
  const std::string message = errorMessage([&] {
    db_.exec("UPDATE problems SET split = 'test' WHERE id = " + std::to_string(problem_));
  });
  EXPECT_TRUE(hasSubstr(message, "CHECK constraint failed"));
  EXPECT_NO_THROW(db_.exec("UPDATE problems SET split = 'heldout'"));
}

TEST_F(SchemaV1Test, RunStatusIsOneOfFour) {
  EXPECT_TRUE(hasSubstr(errorMessage([&] { db_.exec("UPDATE runs SET status = 'ok'"); }),
                        "CHECK constraint failed"));
  for (const char* status : {"running", "done", "failed", "interrupted"}) {
    EXPECT_NO_THROW(db_.exec(std::string("UPDATE runs SET status = '") + status + "'"));
  }
}

TEST_F(SchemaV1Test, ArrayBlobsMustMatchTheirShape) {
  Statement insert = db_.prepare(
      "INSERT INTO scenes (run_id, family, base_pose, points, points_shape) "
      "VALUES (?1, 'box', ?2, ?3, ?4)");
  insert.bind(1, run_);
  insert.bind(2, encodePose(Eigen::Isometry3d::Identity()).bytes);
  const Array points = encodeF32Points({{0.f, 0.f, 0.f}, {1.f, 2.f, 3.f}});
  insert.bind(3, points.bytes);
  insert.bind(4, "[3,3]");  // 2 points stored, 3 claimed
  EXPECT_TRUE(hasSubstr(errorMessage([&] { insert.run(); }), "CHECK constraint failed"));
  insert.bind(4, "[2, 3]");  // whitespace is fine
  EXPECT_NO_THROW(insert.run());
  insert.bindNull(4);  // a blob without its shape
  EXPECT_TRUE(hasSubstr(errorMessage([&] { insert.run(); }), "CHECK constraint failed"));

  // The goal must have the start's length.
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          db_.exec("UPDATE problems SET goal = zeroblob(24), goal_shape = '[3]'");
                        }),
                        "CHECK constraint failed"));
  // Failed trajectories store no waypoints; successful ones a [T, dof] array.
  EXPECT_NO_THROW(
      db_.exec("INSERT INTO trajectories (run_id, problem_id, planner, status) "
               "VALUES (1, 1, 'rrtc', 'timeout')"));
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] {
                  db_.exec(
                      "INSERT INTO trajectories (run_id, problem_id, planner, status, waypoints, "
                      "waypoints_shape) VALUES (1, 1, 'rrtc', 'exact', zeroblob(40), '[3,2]')");
                }),
                "CHECK constraint failed"));
  EXPECT_NO_THROW(
      db_.exec("INSERT INTO trajectories (run_id, problem_id, planner, status, waypoints, "
               "waypoints_shape) VALUES (1, 1, 'rrtc', 'exact', zeroblob(48), '[3,2]')"));
}

TEST_F(SchemaV1Test, RobotJointNamesMatchDof) {
  EXPECT_TRUE(hasSubstr(errorMessage([&] { db_.exec("UPDATE robots SET dof = 3"); }),
                        "CHECK constraint failed"));
}

TEST_F(SchemaV1Test, OneResultPerProblemAndEvalRun) {
  db_.exec(
      "INSERT INTO eval_runs (run_id, suite_hash, planner, settings_json, started_at) "
      "VALUES (1, 'sha256:ab', 'fmp-n', '{}', 't')");
  const std::string insert =
      "INSERT INTO eval_results (eval_run_id, problem_id, status, success_5cm, success_1cm) "
      "VALUES (1, 1, 'solved', 1, 0)";
  db_.exec(insert);
  EXPECT_TRUE(hasSubstr(errorMessage([&] { db_.exec(insert); }),
                        "UNIQUE constraint failed: eval_results.eval_run_id, "
                        "eval_results.problem_id"));
  // A 1 cm success is also a 5 cm success.
  EXPECT_TRUE(hasSubstr(
      errorMessage([&] { db_.exec("UPDATE eval_results SET success_5cm = 0, success_1cm = 1"); }),
      "CHECK constraint failed"));
}

TEST_F(SchemaV1Test, SpecHashIsUnique) {
  const std::string insert =
      "INSERT INTO specs (run_id, name, family, split, json, hash) "
      "VALUES (1, 'shelf', 'shelf', 'train', '{}', 'sha256:01')";
  db_.exec(insert);
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { db_.exec(insert); }), "UNIQUE constraint failed: specs.hash"));
}

TEST_F(SchemaV1Test, CreatedAtDefaultsToUtcIso8601) {
  const std::string created = test::queryText(db_, "SELECT created_at FROM problems");
  ASSERT_EQ(created.size(), 24u) << created;
  EXPECT_EQ(created[10], 'T');
  EXPECT_EQ(created[19], '.');
  EXPECT_EQ(created.back(), 'Z');
}

}  // namespace
}  // namespace fmp::db
