// Typed inserts: every column lands where the schema says, NULLs where a field is absent.
#include "fmp/db/rows.h"

#include <gtest/gtest.h>

#include "fixtures.h"
#include "fmp/db/blob.h"

namespace fmp::db {
namespace {

using test::TempDir;

TEST(Rows, TrajectoryRowRoundTripsWithAndWithoutWaypoints) {
  TempDir dir;
  Database db = Database::open(dir.file("r.db"));
  const int64_t run = test::insertRun(db), robot = test::insertRobot(db, run),
                scene = test::insertScene(db, run);
  const int64_t problem = test::insertProblem(db, run, scene, robot);
  TrajectoryRow row;
  row.run_id = run;
  row.problem_id = problem;
  row.planner = "expert";
  row.status = "success";
  Eigen::MatrixXd w(2, 3);
  w << 0, 0.5, 1, 0.1, 0.6, 1.1;
  row.waypoints = w;
  row.time_s = 1.5;
  row.length_rad = 0.17;
  row.smoothness = 0.0;
  row.jerk = 0.0;
  row.solver_stats_json = R"({"attempts":2})";
  row.seed = 42;
  row.config_hash = "fnv1a64:0123";
  row.attempts = 2;
  const int64_t id = insertTrajectory(db, row);
  Statement st = db.prepare(
      "SELECT planner, status, waypoints, waypoints_shape, time_s, length_rad, solver_stats_json, "
      "seed, "
      "config_hash, attempts FROM trajectories WHERE id = ?1");
  st.bind(1, id);
  ASSERT_TRUE(st.step());
  EXPECT_EQ(st.columnText(0), "expert");
  EXPECT_EQ(st.columnText(1), "success");
  EXPECT_EQ(decodeF64Matrix(st.columnBlob(2), st.columnText(3), "waypoints"), w);
  EXPECT_EQ(st.columnText(3), "[2,3]");
  EXPECT_DOUBLE_EQ(st.columnDouble(4), 1.5);
  EXPECT_DOUBLE_EQ(st.columnDouble(5), 0.17);
  EXPECT_EQ(st.columnText(6), R"({"attempts":2})");
  EXPECT_EQ(st.columnInt64(7), 42);
  EXPECT_EQ(st.columnText(8), "fnv1a64:0123");
  EXPECT_EQ(st.columnInt64(9), 2);

  // A failed answer: no path and no metrics, stored as NULLs.
  TrajectoryRow failed = row;
  failed.status = "seed_failed";
  failed.waypoints.reset();
  failed.length_rad.reset();
  failed.smoothness.reset();
  failed.jerk.reset();
  failed.config_hash = "fnv1a64:4567";
  const int64_t id2 = insertTrajectory(db, failed);
  EXPECT_EQ(
      test::queryInt(db, "SELECT count(*) FROM trajectories WHERE id = " + std::to_string(id2) +
                             " AND waypoints IS NULL AND waypoints_shape IS NULL AND length_rad IS "
                             "NULL AND jerk IS NULL"),
      1);
}

TEST(Rows, ModelRowKeepsAMissingFileHashNull) {
  TempDir dir;
  Database db = Database::open(dir.file("m.db"));
  const int64_t run = test::insertRun(db);
  const int64_t a = insertModel(
      db, {run, "m", "m.pt", std::string("fnv1a64:ab"), "{}", "{}", "{}", "fnv1a64:cd"});
  const int64_t b = insertModel(db, {run, "n", "n.pt", std::nullopt, "{}", "{}", "{}", "unknown"});
  EXPECT_EQ(test::queryText(db, "SELECT file_hash FROM models WHERE id = " + std::to_string(a)),
            "fnv1a64:ab");
  EXPECT_EQ(test::queryInt(db, "SELECT count(*) FROM models WHERE file_hash IS NULL AND id = " +
                                   std::to_string(b)),
            1);
  EXPECT_EQ(test::queryText(db, "SELECT dataset_hash FROM models WHERE id = " + std::to_string(b)),
            "unknown");
}

TEST(Rows, EvalAndDiversityResultsLandInTheirColumnsWithNullsForWhatIsAbsent) {
  TempDir dir;
  Database db = Database::open(dir.file("e.db"));
  const int64_t run = test::insertRun(db), robot = test::insertRobot(db, run),
                scene = test::insertScene(db, run);
  const int64_t problem = test::insertProblem(db, run, scene, robot);
  db.exec(
      "INSERT INTO eval_runs (run_id, suite_hash, planner, settings_json, started_at) VALUES (" +
      std::to_string(run) + ", 'fnv1a64:00', 'rrtc', '{}', 'now')");
  const int64_t eval_run = db.lastInsertId();
  EvalResultRow row;
  row.eval_run_id = eval_run;
  row.problem_id = problem;
  row.status = "success";
  row.time_s = 0.25;
  row.success_5cm = true;
  row.success_1cm = false;
  row.length_rad = 1.5;
  row.smoothness = 0.01;
  row.jerk = 0.002;
  row.candidates_checked = 7;
  row.min_clearance_m = 0.03;
  row.min_self_clearance_m = 0.04;
  row.max_step_rad = 0.12;
  row.waypoints = 33;
  row.goal_distance_rad = 0.001;
  row.details_json = R"({"family":"bins"})";
  row.run_id = run;
  const int64_t id = insertEvalResult(db, row);
  EXPECT_EQ(test::queryText(
                db,
                "SELECT eval_run_id || '|' || problem_id || '|' || coalesce(trajectory_id, 'NULL') "
                "|| '|' || status || '|' || time_s || '|' || success_5cm || '|' || success_1cm || "
                "'|' || length_rad || '|' || smoothness || '|' || jerk || '|' || "
                "candidates_checked || '|' || min_clearance_m || '|' || details_json || '|' || "
                "run_id || '|' || min_self_clearance_m || '|' || max_step_rad || '|' || waypoints "
                "|| '|' || goal_distance_rad FROM eval_results WHERE id = " +
                    std::to_string(id)),
            std::to_string(eval_run) + "|" + std::to_string(problem) +
                "|NULL|success|0.25|1|0|1.5|0.01|0.002|7|0.03|{\"family\":\"bins\"}|" +
                std::to_string(run) + "|0.04|0.12|33|0.001");
  // A task without a measured path: its metrics are NULL.
  EvalResultRow failed;
  const int64_t other = test::insertProblem(db, run, scene, robot);
  failed.eval_run_id = eval_run;
  failed.problem_id = other;
  failed.status = "timeout";
  failed.run_id = run;
  const int64_t id2 = insertEvalResult(db, failed);
  EXPECT_EQ(
      test::queryInt(db, "SELECT count(*) FROM eval_results WHERE id = " + std::to_string(id2) +
                             " AND length_rad IS NULL AND smoothness IS NULL AND jerk IS NULL "
                             "AND min_clearance_m IS NULL AND min_self_clearance_m IS NULL AND "
                             "max_step_rad IS NULL AND waypoints IS NULL AND goal_distance_rad "
                             "IS NULL AND trajectory_id IS NULL AND success_5cm = 0"),
      1);

  DiversityResultRow d;
  d.eval_run_id = eval_run;
  d.problem_id = problem;
  d.run_id = run;
  d.candidates = 10;
  d.joint_diversity_rad = 0.5;
  d.joint_diversity_std = 0.1;
  d.ee_diversity_m = 0.2;
  d.ee_diversity_std = 0.05;
  d.goal_reaching = 9;
  d.collision_free = 8;
  d.both_ok = 7;
  d.time_s = 1.25;
  const int64_t did = insertDiversityResult(db, d);
  EXPECT_EQ(test::queryText(db,
                            "SELECT candidates || '|' || joint_diversity_rad || '|' || "
                            "joint_diversity_std || '|' || ee_diversity_m || '|' || "
                            "ee_diversity_std || '|' || goal_reaching || '|' || collision_free || "
                            "'|' || both_ok || '|' || time_s || '|' || details_json FROM "
                            "diversity_results WHERE id = " +
                                std::to_string(did)),
            "10|0.5|0.1|0.2|0.05|9|8|7|1.25|{}");
  DiversityResultRow none = d;
  none.problem_id = other;
  none.joint_diversity_rad.reset();
  none.joint_diversity_std.reset();
  none.ee_diversity_m.reset();
  none.ee_diversity_std.reset();
  const int64_t nid = insertDiversityResult(db, none);
  EXPECT_EQ(test::queryInt(
                db, "SELECT count(*) FROM diversity_results WHERE id = " + std::to_string(nid) +
                        " AND joint_diversity_rad IS NULL AND ee_diversity_std IS NULL"),
            1);
}

}  // namespace
}  // namespace fmp::db
