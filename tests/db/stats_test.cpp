// Tests of computeStats / printStats / statsToJson on a database with known rows.
#include "fmp/db/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include "fixtures.h"

namespace fmp::db {
namespace {

using test::hasSubstr;

// A trajectory of `problem` with `rows` waypoints; metrics as given (nullopt stores NULL).
void insertTrajectory(Database& db, int64_t run, int64_t problem, const std::string& status,
                      std::optional<double> length, int rows,
                      const std::string& planner = "rrtc+ipopt") {
  Statement insert = db.prepare(
      "INSERT INTO trajectories (run_id, problem_id, planner, status, waypoints, waypoints_shape, "
      "time_s, length_rad, smoothness, jerk) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
  insert.bind(1, run);
  insert.bind(2, problem);
  insert.bind(3, planner);
  insert.bind(4, status);
  if (rows > 0) {
    bindArray(insert, 5, 6, encodeF64Matrix(Eigen::MatrixXd::Zero(rows, 2)));
  } else {
    insert.bindNull(5);
    insert.bindNull(6);
  }
  if (length) {
    insert.bind(7, *length / 10.0);
    insert.bind(8, *length);
    insert.bind(9, *length / 100.0);
    insert.bind(10, *length / 1000.0);
  } else {
    for (int i = 7; i <= 10; ++i) insert.bindNull(i);
  }
  insert.run();
}

class StatsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Database db = Database::open(path_);
    const int64_t run = test::insertRun(db);
    const int64_t robot = test::insertRobot(db, run);
    // Two tabletop scenes with 3 problems, one shelf1 scene with 2 (one of them 'val').
    const int64_t table1 = test::insertScene(db, run);
    const int64_t table2 = test::insertScene(db, run);
    const int64_t shelf = test::insertScene(db, run);
    db.exec("UPDATE scenes SET family = 'shelf1' WHERE id = " + std::to_string(shelf));
    const int64_t p1 = test::insertProblem(db, run, table1, robot);
    const int64_t p2 = test::insertProblem(db, run, table1, robot);
    const int64_t p3 = test::insertProblem(db, run, table2, robot);
    const int64_t p4 = test::insertProblem(db, run, shelf, robot);
    const int64_t p5 = test::insertProblem(db, run, shelf, robot);
    db.exec("UPDATE problems SET family = 'shelf1' WHERE scene_id = " + std::to_string(shelf));
    db.exec("UPDATE problems SET split = 'val' WHERE id = " + std::to_string(p5));

    // tabletop successes: lengths 3, 1, 4, 2 (waypoints 5, 3, 9, 7); one timeout.
    insertTrajectory(db, run, p1, "success", 3.0, 5);
    insertTrajectory(db, run, p2, "success", 1.0, 3);
    insertTrajectory(db, run, p3, "success", 4.0, 9);
    insertTrajectory(db, run, p3, "success", 2.0, 7, "bitstar");
    insertTrajectory(db, run, p1, "timeout", std::nullopt, 0, "bitstar");
    // shelf1: one success of length 10 with no recorded jerk, one seed failure.
    insertTrajectory(db, run, p4, "success", 10.0, 11);
    db.exec("UPDATE trajectories SET jerk = NULL WHERE length_rad = 10.0");
    insertTrajectory(db, run, p5, "seed_failed", std::nullopt, 0);
  }

  test::TempDir dir_;
  std::string path_ = dir_.file("stats.db");
};

TEST(DistributionTest, KnownValues) {
  const Distribution dut = distributionOf({3.0, 1.0, 2.0, 5.0, 4.0});
  EXPECT_EQ(dut.n, 5);
  EXPECT_DOUBLE_EQ(dut.mean, 3.0);
  EXPECT_DOUBLE_EQ(dut.std, std::sqrt(2.0));  // population: (4 + 1 + 0 + 1 + 4) / 5
  EXPECT_DOUBLE_EQ(dut.min, 1.0);
  EXPECT_DOUBLE_EQ(dut.p50, 3.0);
  EXPECT_DOUBLE_EQ(dut.p95, 4.8);  // rank 0.95 * 4 = 3.8, between 4 and 5
  EXPECT_DOUBLE_EQ(dut.max, 5.0);

  EXPECT_DOUBLE_EQ(distributionOf({4.0, 1.0, 3.0, 2.0}).p50, 2.5);
  const Distribution one = distributionOf({7.0});
  EXPECT_DOUBLE_EQ(one.p95, 7.0);
  EXPECT_DOUBLE_EQ(one.std, 0.0);

  const Distribution empty = distributionOf({});
  EXPECT_EQ(empty.n, 0);
  EXPECT_TRUE(std::isnan(empty.mean));
  EXPECT_TRUE(std::isnan(empty.p50));
}

TEST_F(StatsTest, CountsByFamilySplitPlannerAndStatus) {
  Database db = Database::open(path_, OpenMode::ReadOnly);
  const DatasetStats dut = computeStats(db);

  EXPECT_EQ(dut.path, path_);
  EXPECT_EQ(dut.runs, 1);
  EXPECT_EQ(dut.scenes, 3);
  EXPECT_EQ(dut.problems, 5);
  EXPECT_EQ(dut.trajectories, 7);
  EXPECT_EQ(dut.scenes_by_family, (std::map<std::string, int64_t>{{"shelf1", 1}, {"tabletop", 2}}));
  EXPECT_EQ(dut.problems_by_family,
            (std::map<std::string, int64_t>{{"shelf1", 2}, {"tabletop", 3}}));
  EXPECT_EQ(dut.problems_by_split, (std::map<std::string, int64_t>{{"train", 4}, {"val", 1}}));
  EXPECT_EQ(dut.trajectories_by_family,
            (std::map<std::string, int64_t>{{"shelf1", 2}, {"tabletop", 5}}));
  EXPECT_EQ(dut.successes_by_family,
            (std::map<std::string, int64_t>{{"shelf1", 1}, {"tabletop", 4}}));
  EXPECT_EQ(dut.trajectories_by_planner,
            (std::map<std::string, int64_t>{{"bitstar", 2}, {"rrtc+ipopt", 5}}));
  EXPECT_EQ(dut.trajectories_by_status,
            (std::map<std::string, int64_t>{{"seed_failed", 1}, {"success", 5}, {"timeout", 1}}));
}

TEST_F(StatsTest, DistributionsOverSuccessfulTrajectories) {
  Database db = Database::open(path_, OpenMode::ReadOnly);
  const DatasetStats dut = computeStats(db);

  ASSERT_EQ(dut.success_by_family.count("tabletop"), 1u);
  const TrajectoryMetrics& table = dut.success_by_family.at("tabletop");
  EXPECT_EQ(table.length_rad.n, 4);
  EXPECT_DOUBLE_EQ(table.length_rad.mean, 2.5);
  EXPECT_DOUBLE_EQ(table.length_rad.min, 1.0);
  EXPECT_DOUBLE_EQ(table.length_rad.max, 4.0);
  EXPECT_DOUBLE_EQ(table.length_rad.p50, 2.5);
  EXPECT_DOUBLE_EQ(table.time_s.mean, 0.25);
  EXPECT_DOUBLE_EQ(table.smoothness.max, 0.04);
  EXPECT_DOUBLE_EQ(table.waypoints.p50, 6.0);  // of 3, 5, 7, 9
  EXPECT_DOUBLE_EQ(table.waypoints.min, 3.0);

  const TrajectoryMetrics& shelf = dut.success_by_family.at("shelf1");
  EXPECT_EQ(shelf.length_rad.n, 1);
  EXPECT_DOUBLE_EQ(shelf.length_rad.p95, 10.0);
  EXPECT_EQ(shelf.jerk.n, 0);  // NULL jerk left out
  EXPECT_TRUE(std::isnan(shelf.jerk.mean));

  EXPECT_EQ(dut.success_all.length_rad.n, 5);
  EXPECT_DOUBLE_EQ(dut.success_all.length_rad.mean, 4.0);  // (1 + 2 + 3 + 4 + 10) / 5
  EXPECT_DOUBLE_EQ(dut.success_all.length_rad.p50, 3.0);
  EXPECT_EQ(dut.success_all.jerk.n, 4);
}

TEST_F(StatsTest, PrintsAlignedTables) {
  Database db = Database::open(path_, OpenMode::ReadOnly);
  std::ostringstream out;
  printStats(computeStats(db), out);
  const std::string text = out.str();
  EXPECT_TRUE(hasSubstr(text, path_ + ": 1 runs, 3 scenes, 5 problems, 7 trajectories"));
  EXPECT_TRUE(hasSubstr(text, "  family    scenes  problems  trajectories  success\n"));
  EXPECT_TRUE(hasSubstr(text, "  shelf1         1         2             2        1\n"));
  EXPECT_TRUE(hasSubstr(text, "  tabletop       2         3             5        4\n"));
  EXPECT_TRUE(hasSubstr(text, "successful trajectories, family tabletop"));
  EXPECT_TRUE(hasSubstr(text, "  length_rad  4 "));
  // The tabletop metric table: header, rule and five rows, right-aligned to one width.
  const size_t begin = text.find("\n", text.find("family tabletop")) + 1;
  std::istringstream block(text.substr(begin));
  std::string line;
  std::getline(block, line);
  const size_t width = line.size();
  EXPECT_TRUE(hasSubstr(line, "  metric      n"));
  for (int i = 0; i < 6; ++i) {
    std::getline(block, line);
    EXPECT_EQ(line.size(), width) << line;
  }
  EXPECT_TRUE(hasSubstr(text, "  jerk        0     -"));  // shelf1: no values
}

TEST_F(StatsTest, JsonHoldsTheSameNumbers) {
  Database db = Database::open(path_, OpenMode::ReadOnly);
  const nlohmann::json dut = statsToJson(computeStats(db));
  EXPECT_EQ(dut["counts"]["trajectories"], 7);
  EXPECT_EQ(dut["trajectories_by_status"]["success"], 5);
  EXPECT_EQ(dut["problems_by_split"]["val"], 1);
  EXPECT_EQ(dut["success"]["by_family"]["tabletop"]["length_rad"]["mean"], 2.5);
  EXPECT_EQ(dut["success"]["all"]["length_rad"]["n"], 5);
  EXPECT_TRUE(dut["success"]["by_family"]["shelf1"]["jerk"]["mean"].is_null());
}

TEST(StatsEmptyTest, EmptyDatabase) {
  test::TempDir dir;
  Database db = Database::open(dir.file("empty.db"));
  const DatasetStats dut = computeStats(db);
  EXPECT_EQ(dut.trajectories, 0);
  EXPECT_TRUE(dut.success_by_family.empty());
  EXPECT_EQ(dut.success_all.length_rad.n, 0);
  std::ostringstream out;
  printStats(dut, out);
  EXPECT_TRUE(hasSubstr(out.str(), "(none)"));
}

}  // namespace
}  // namespace fmp::db
