// Tests of mergeShards: counts, remapped foreign keys, de-duplication, idempotency, skipped shards.
#include "fmp/db/merge.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "fixtures.h"
#include "fmp/db/inspect.h"
#include "fmp/db/schema.h"

namespace fmp::db {
namespace {

using test::hasSubstr;
using test::queryInt;
using test::queryText;

// What a test shard holds, so expectations can be summed.
struct ShardSpec {
  int tag = 1;     // makes rows of different shards distinguishable
  int scenes = 2;  // each with 2 problems and one trajectory per problem
  std::string spec_hash = "fnv1a64:spec-a";
  bool second_robot = false;   // also a robot with another URDF (not de-duplicated)
  bool leave_running = false;  // the run stays 'running' (a killed job)
};

// Inserts a run distinguishable from other shards' (generate runs of different jobs differ in
// settings and start time) and returns its id.
int64_t insertShardRun(Database& db, int tag, bool done) {
  const int64_t run = test::insertRun(db);
  Statement update = db.prepare(
      "UPDATE runs SET kind = 'generate', seed = ?2, settings_json = json_object('shard', ?2), "
      "started_at = ?3, status = ?4, ended_at = ?5, note = 'job ' || ?2 WHERE id = ?1");
  update.bind(1, run);
  update.bind(2, static_cast<int64_t>(tag));
  update.bind(3, "2024-01-0" + std::to_string(tag % 9 + 1) + "T00:00:00.000Z");
  update.bind(4, done ? "done" : "running");
  if (done) {
    update.bind(5, "2024-02-01T00:00:00.000Z");
  } else {
    update.bindNull(5);
  }
  update.run();
  return run;
}

// Builds a shard like `fmp generate` + `fmp expert` would: run, robot(s), spec, scenes,
// problems, trajectories with waypoints. Scene obstacles, problem and trajectory seeds encode
// (tag, index) so a copied row can be traced to its shard row.
void makeShard(const std::string& path, const ShardSpec& spec) {
  Database db = Database::open(path);
  const int64_t run = insertShardRun(db, spec.tag, !spec.leave_running);
  const int64_t robot = test::insertRobot(db, run);
  int64_t other_robot = robot;
  if (spec.second_robot) {
    other_robot = test::insertRobot(db, run);
    db.exec("UPDATE robots SET urdf_hash = 'sha256:11', name = 'other' WHERE id = " +
            std::to_string(other_robot));
  }
  Statement insert_spec = db.prepare(
      "INSERT INTO specs (run_id, name, family, split, json, hash) "
      "VALUES (?1, 'mini', 'tabletop', 'train', '{}', ?2)");
  insert_spec.bind(1, run);
  insert_spec.bind(2, spec.spec_hash);
  insert_spec.run();
  const int64_t spec_id = db.lastInsertId();

  for (int s = 0; s < spec.scenes; ++s) {
    const int64_t scene = test::insertScene(db, run);
    Statement update = db.prepare(
        "UPDATE scenes SET spec_id = ?2, obstacles_json = json_array(?3, ?4) WHERE id = ?1");
    update.bind(1, scene);
    update.bind(2, spec_id);
    update.bind(3, static_cast<int64_t>(spec.tag));
    update.bind(4, static_cast<int64_t>(s));
    update.run();
    for (int p = 0; p < 2; ++p) {
      const int64_t problem = test::insertProblem(db, run, scene, p == 0 ? robot : other_robot);
      const int64_t seed = spec.tag * 1000 + s * 10 + p;
      db.exec("UPDATE problems SET seed = " + std::to_string(seed) +
              " WHERE id = " + std::to_string(problem));
      Eigen::MatrixXd waypoints(3, 2);
      waypoints << 0.0, 0.5, 0.5, 0.0, 1.0, -0.5;
      waypoints(1, 1) = static_cast<double>(seed);  // traceable content
      Statement trajectory = db.prepare(
          "INSERT INTO trajectories (run_id, problem_id, planner, status, waypoints, "
          "waypoints_shape, time_s, length_rad, seed, config_hash, attempts) "
          "VALUES (?1, ?2, 'rrtc+ipopt', 'success', ?3, ?4, 0.5, 1.5, ?5, 'fnv1a64:cfg', 1)");
      trajectory.bind(1, run);
      trajectory.bind(2, problem);
      bindArray(trajectory, 3, 4, encodeF64Matrix(waypoints));
      trajectory.bind(5, seed);
      trajectory.run();
    }
  }
}

int64_t rows(Database& db, const std::string& table) {
  return queryInt(db, "SELECT count(*) FROM " + table);
}

// (problem seed, its scene's obstacles, its robot's URDF hash, its trajectory's first waypoint
// row) for every problem: identical in a shard and in the merged rows that came from it.
std::set<std::string> problemFingerprints(Database& db) {
  std::set<std::string> out;
  Statement statement = db.prepare(
      "SELECT p.seed, s.obstacles_json, r.urdf_hash, hex(t.waypoints), t.seed, sp.hash "
      "FROM problems p JOIN scenes s ON s.id = p.scene_id JOIN robots r ON r.id = p.robot_id "
      "JOIN trajectories t ON t.problem_id = p.id JOIN specs sp ON sp.id = s.spec_id");
  while (statement.step()) {
    std::string row;
    for (int i = 0; i < statement.columnCount(); ++i) row += statement.columnText(i) + "|";
    out.insert(row);
  }
  return out;
}

class MergeTest : public ::testing::Test {
 protected:
  test::TempDir dir_;
};

TEST_F(MergeTest, CopiesEveryRowAndRemapsEveryForeignKey) {
  const std::string a = dir_.file("a.db");
  const std::string b = dir_.file("b.db");
  makeShard(a, {1, 2, "fnv1a64:spec-a", false, false});
  makeShard(b, {2, 3, "fnv1a64:spec-a", true, false});  // same spec and first robot as a
  const std::string out_path = dir_.file("out.db");

  const MergeReport dut = mergeShards(out_path, {a, b});

  EXPECT_EQ(dut.shards_merged, 2);
  EXPECT_EQ(dut.shards_skipped, 0);
  EXPECT_TRUE(dut.skipped_reasons.empty());
  EXPECT_EQ(dut.rows_copied.at("runs"), 2);
  EXPECT_EQ(dut.rows_copied.at("robots"), 2);  // 1 + 2, the shared one de-duplicated
  EXPECT_EQ(dut.rows_copied.at("specs"), 1);   // same hash
  EXPECT_EQ(dut.rows_copied.at("scenes"), 5);
  EXPECT_EQ(dut.rows_copied.at("problems"), 10);
  EXPECT_EQ(dut.rows_copied.at("trajectories"), 10);
  EXPECT_EQ(dut.totalRows(), 2 + 2 + 1 + 5 + 10 + 10);

  Database out = Database::open(out_path, OpenMode::ReadOnly);
  EXPECT_EQ(rows(out, "runs"), 3);  // two copied + the merge run
  EXPECT_EQ(rows(out, "robots"), 2);
  EXPECT_EQ(rows(out, "specs"), 1);
  EXPECT_EQ(rows(out, "scenes"), 5);
  EXPECT_EQ(rows(out, "problems"), 10);
  EXPECT_EQ(rows(out, "trajectories"), 10);
  const CheckReport check_report = check(out);
  EXPECT_TRUE(check_report.ok) << (check_report.problems.empty() ? "" : check_report.problems[0]);

  // Every merged problem points at the copies of its own scene, robot, spec and trajectory.
  std::set<std::string> expected;
  for (const std::string& shard : {a, b}) {
    Database source = Database::open(shard, OpenMode::ReadOnly);
    const std::set<std::string> rows_of_shard = problemFingerprints(source);
    expected.insert(rows_of_shard.begin(), rows_of_shard.end());
  }
  EXPECT_EQ(expected.size(), 10u);
  EXPECT_EQ(problemFingerprints(out), expected);

  // Provenance: data rows name the copied run of their shard, which keeps its fields.
  EXPECT_EQ(queryText(out,
                      "SELECT r.note FROM scenes s JOIN runs r ON r.id = s.run_id "
                      "WHERE json_extract(s.obstacles_json, '$[0]') = 2 LIMIT 1"),
            "merged from " + b + " run 1; job 2");
  EXPECT_EQ(queryInt(out,
                     "SELECT count(*) FROM trajectories t JOIN problems p "
                     "ON p.id = t.problem_id WHERE t.run_id <> p.run_id"),
            0);
  EXPECT_EQ(
      queryText(out, "SELECT started_at FROM runs WHERE note LIKE 'merged from %a.db run 1%'"),
      "2024-01-02T00:00:00.000Z");
  EXPECT_EQ(queryText(out, "SELECT status FROM runs WHERE note LIKE 'merged from %a.db run 1%'"),
            "done");

  // The merge's own run lists both shards with their row counts.
  EXPECT_EQ(queryText(out, "SELECT kind || '/' || status FROM runs WHERE id = " +
                               std::to_string(dut.run_id)),
            "merge/done");
  const auto settings = nlohmann::json::parse(
      queryText(out, "SELECT settings_json FROM runs WHERE id = " + std::to_string(dut.run_id)));
  ASSERT_EQ(settings.at("shards").size(), 2u);
  EXPECT_EQ(settings["shards"][1]["path"], b);
  EXPECT_EQ(settings["shards"][1]["rows"]["scenes"], 3);
  EXPECT_EQ(settings["shards"][1]["content_hash"].get<std::string>().rfind("fnv1a64:", 0), 0u);
}

TEST_F(MergeTest, MergingAgainIsIdempotent) {
  const std::string a = dir_.file("a.db");
  const std::string b = dir_.file("b.db");
  makeShard(a, {1, 2, "fnv1a64:spec-a", false, false});
  makeShard(b, {2, 1, "fnv1a64:spec-b", false, false});
  const std::string out_path = dir_.file("out.db");
  ASSERT_EQ(mergeShards(out_path, {a, b}).shards_merged, 2);

  const MergeReport dut = mergeShards(out_path, {b, a, a});

  EXPECT_EQ(dut.shards_merged, 0);
  EXPECT_EQ(dut.shards_skipped, 3);
  EXPECT_EQ(dut.shards_already_merged, 3);
  ASSERT_EQ(dut.skipped_reasons.size(), 3u);
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[0], b + ": already merged"));
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[1], a + ": already merged"));
  EXPECT_EQ(dut.totalRows(), 0);
  Database out = Database::open(out_path, OpenMode::ReadOnly);
  EXPECT_EQ(rows(out, "runs"), 4);  // two copied, two merge runs
  EXPECT_EQ(rows(out, "specs"), 2);
  EXPECT_EQ(rows(out, "scenes"), 3);
  EXPECT_EQ(rows(out, "problems"), 6);
  EXPECT_EQ(rows(out, "trajectories"), 6);
}

TEST_F(MergeTest, SameShardTwiceInOneCallIsCopiedOnce) {
  const std::string a = dir_.file("a.db");
  makeShard(a, {});
  const MergeReport dut = mergeShards(dir_.file("out.db"), {a, a});
  EXPECT_EQ(dut.shards_merged, 1);
  EXPECT_EQ(dut.shards_already_merged, 1);
  EXPECT_EQ(dut.rows_copied.at("problems"), 4);
}

TEST_F(MergeTest, IncompleteShardIsSkippedUnlessIncluded) {
  const std::string a = dir_.file("a.db");
  const std::string killed = dir_.file("killed.db");
  makeShard(a, {1, 1, "fnv1a64:spec-a", false, false});
  makeShard(killed, {2, 2, "fnv1a64:spec-b", false, true});
  const std::string out_path = dir_.file("out.db");

  const MergeReport skipped = mergeShards(out_path, {a, killed});
  EXPECT_EQ(skipped.shards_merged, 1);
  EXPECT_EQ(skipped.shards_skipped, 1);
  EXPECT_EQ(skipped.shards_already_merged, 0);
  ASSERT_EQ(skipped.skipped_reasons.size(), 1u);
  EXPECT_TRUE(hasSubstr(skipped.skipped_reasons[0], killed + ": incomplete"));
  EXPECT_TRUE(hasSubstr(skipped.skipped_reasons[0], "run 1 (generate)"));
  EXPECT_TRUE(hasSubstr(skipped.skipped_reasons[0], "--include-incomplete"));
  {
    Database out = Database::open(out_path, OpenMode::ReadOnly);
    EXPECT_EQ(rows(out, "scenes"), 1);
  }

  MergeOptions options;
  options.include_incomplete = true;
  const MergeReport included = mergeShards(out_path, {a, killed}, options);
  EXPECT_EQ(included.shards_merged, 1);
  EXPECT_EQ(included.shards_already_merged, 1);
  EXPECT_EQ(included.rows_copied.at("scenes"), 2);
  {
    Database out = Database::open(out_path, OpenMode::ReadOnly);
    EXPECT_EQ(rows(out, "scenes"), 3);
    EXPECT_EQ(queryInt(out, "SELECT count(*) FROM runs WHERE status = 'running'"), 1);
  }

  // The job is resumed and finishes: its shard changed, but copying it again would duplicate
  // the rows merged above, so it is refused.
  {
    Database shard = Database::open(killed);
    db::Statement finish =
        shard.prepare("UPDATE runs SET status = 'done', ended_at = '2024-03-01T00:00:00.000Z'");
    finish.run();
  }
  const MergeReport changed = mergeShards(out_path, {killed}, options);
  EXPECT_EQ(changed.shards_merged, 0);
  ASSERT_EQ(changed.skipped_reasons.size(), 1u);
  EXPECT_TRUE(hasSubstr(changed.skipped_reasons[0], killed + ": its run 1 is already in"));
  EXPECT_TRUE(hasSubstr(changed.skipped_reasons[0], "would duplicate rows"));
}

TEST_F(MergeTest, UnreadableShardsAreReportedWithTheirPath) {
  const std::string a = dir_.file("a.db");
  makeShard(a, {});
  const std::string text = dir_.file("notes.txt");
  std::ofstream(text) << "this is not a database, it only has to be long enough to have a header\n";
  const std::string missing = dir_.file("missing.db");
  const std::string out_path = dir_.file("out.db");

  const MergeReport dut = mergeShards(out_path, {text, a, missing, out_path});

  EXPECT_EQ(dut.shards_merged, 1);
  EXPECT_EQ(dut.shards_skipped, 3);
  ASSERT_EQ(dut.skipped_reasons.size(), 3u);
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[0], text + ": not an SQLite database"));
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[1], missing + ": no such database file"));
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[2], out_path + ": is the merge output itself"));
  Database out = Database::open(out_path, OpenMode::ReadOnly);
  EXPECT_EQ(rows(out, "problems"), 4);
  const auto settings = nlohmann::json::parse(
      queryText(out, "SELECT settings_json FROM runs WHERE id = " + std::to_string(dut.run_id)));
  EXPECT_EQ(settings.at("skipped").size(), 3u);
}

TEST_F(MergeTest, OlderSchemaShardAsksForMigration) {
  const std::string old_path = dir_.file("v2.db");
  {
    // A file as a build with schema v2 wrote it.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(old_path.c_str(), &raw), SQLITE_OK);
    std::string sql;
    for (const Migration& step : migrations()) {
      if (step.version <= 2) sql += step.sql;
    }
    sql +=
        "PRAGMA user_version = 2; PRAGMA application_id = " + std::to_string(kApplicationId) + ";";
    EXPECT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  const MergeReport dut = mergeShards(dir_.file("out.db"), {old_path});
  EXPECT_EQ(dut.shards_merged, 0);
  ASSERT_EQ(dut.skipped_reasons.size(), 1u);
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[0], old_path + ": schema version 2 is older"));
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[0], "fmp db init " + old_path));
}

TEST_F(MergeTest, FailingShardLeavesEarlierShardsMergedAndItselfAbsent) {
  const std::string a = dir_.file("a.db");
  const std::string broken = dir_.file("broken.db");
  const std::string c = dir_.file("c.db");
  makeShard(a, {1, 1, "fnv1a64:spec-a", false, false});
  makeShard(broken, {2, 2, "fnv1a64:spec-b", false, false});
  makeShard(c, {3, 1, "fnv1a64:spec-c", false, false});
  {
    // A problem whose scene is gone: the copy fails on the foreign key, half-way through.
    Database db = Database::open(broken);
    db.exec("PRAGMA foreign_keys = OFF");
    db.exec("UPDATE problems SET scene_id = 99 WHERE id = 3");
  }
  const std::string out_path = dir_.file("out.db");

  const MergeReport dut = mergeShards(out_path, {a, broken, c});

  EXPECT_EQ(dut.shards_merged, 2);
  ASSERT_EQ(dut.skipped_reasons.size(), 1u);
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[0], broken + ": "));
  EXPECT_TRUE(hasSubstr(dut.skipped_reasons[0], "FOREIGN KEY constraint failed"));
  EXPECT_EQ(dut.rows_copied.at("runs"), 2);
  EXPECT_EQ(dut.rows_copied.at("scenes"), 2);
  Database out = Database::open(out_path, OpenMode::ReadOnly);
  EXPECT_EQ(rows(out, "specs"), 2);
  EXPECT_EQ(rows(out, "scenes"), 2);
  EXPECT_EQ(rows(out, "problems"), 4);
  EXPECT_EQ(queryInt(out, "SELECT count(*) FROM runs WHERE note LIKE '%broken.db%'"), 0);
  EXPECT_TRUE(check(out).ok);
}

TEST_F(MergeTest, EvaluationRowsAreRemappedToo) {
  const std::string a = dir_.file("a.db");
  makeShard(a, {});
  const std::string out_path = dir_.file("out.db");
  {
    Database db = Database::open(a);
    db.exec(
        "INSERT INTO models (run_id, name, path, config_json, normalization_json, dataset_hash) "
        "VALUES (1, 'fmp', 'm.pt', '{}', '{}', 'fnv1a64:d');"
        "INSERT INTO eval_runs (run_id, suite_hash, planner, model_id, settings_json, started_at) "
        "VALUES (1, 'fnv1a64:s', 'fmp-1', 1, '{}', '2024-01-01T00:00:00.000Z');"
        "INSERT INTO eval_results (eval_run_id, problem_id, trajectory_id, status, success_5cm, "
        "success_1cm) VALUES (1, 3, 3, 'success', 1, 0);");
  }
  makeShard(dir_.file("first.db"), {5, 3, "fnv1a64:spec-z", false, false});
  ASSERT_EQ(mergeShards(out_path, {dir_.file("first.db")}).shards_merged, 1);  // ids now differ

  const MergeReport dut = mergeShards(out_path, {a});

  EXPECT_EQ(dut.rows_copied.at("models"), 1);
  EXPECT_EQ(dut.rows_copied.at("eval_runs"), 1);
  EXPECT_EQ(dut.rows_copied.at("eval_results"), 1);
  Database out = Database::open(out_path, OpenMode::ReadOnly);
  EXPECT_TRUE(check(out).ok);
  // The result still names the problem with seed 1010 (shard a, scene 1, problem 0) and its
  // trajectory, and the run of its model.
  EXPECT_EQ(
      queryInt(out, "SELECT p.seed FROM eval_results e JOIN problems p ON p.id = e.problem_id"),
      1010);
  EXPECT_EQ(queryInt(out,
                     "SELECT t.seed FROM eval_results e JOIN trajectories t "
                     "ON t.id = e.trajectory_id"),
            1010);
  EXPECT_EQ(queryInt(out,
                     "SELECT count(*) FROM eval_runs e JOIN models m ON m.id = e.model_id "
                     "WHERE m.run_id = e.run_id AND m.dataset_hash = 'fnv1a64:d'"),
            1);
}

TEST_F(MergeTest, UnknownTableIsRefused) {
  const std::string out_path = dir_.file("out.db");
  {
    Database out = Database::open(out_path);
    out.exec("CREATE TABLE notes (id INTEGER PRIMARY KEY, text TEXT)");
  }
  const std::string message = test::errorMessage([&] { mergeShards(out_path, {}); });
  EXPECT_TRUE(hasSubstr(message, out_path + ": merge: table 'notes' is not known"));
}

}  // namespace
}  // namespace fmp::db
