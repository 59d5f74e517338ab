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

}  // namespace
}  // namespace fmp::db
