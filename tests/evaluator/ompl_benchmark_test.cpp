// The OMPL benchmark export: a results file of known rows, read back with SQLite's own API.
#include "fmp/evaluator/ompl_benchmark.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/version.h"
#include "fmp/db/database.h"
#include "fmp/db/provenance.h"
#include "fmp/db/rows.h"
#include "fmp/db/schema.h"

namespace fmp::evaluator {
namespace {

/// A plain SQLite connection to a file that is not an fmp database (the export's output).
class ForeignFile {
 public:
  explicit ForeignFile(const std::string& path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
      ADD_FAILURE() << path << ": " << sqlite3_errmsg(db_);
  }
  ForeignFile(const ForeignFile&) = delete;
  ForeignFile& operator=(const ForeignFile&) = delete;
  ~ForeignFile() { sqlite3_close(db_); }

  /// Every row of `sql`, each cell as text ("NULL" for NULL).
  std::vector<std::vector<std::string>> rows(const std::string& sql) const {
    sqlite3_stmt* st = nullptr;
    std::vector<std::vector<std::string>> out;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db_);
      return out;
    }
    while (sqlite3_step(st) == SQLITE_ROW) {
      std::vector<std::string> row;
      for (int i = 0; i < sqlite3_column_count(st); ++i) {
        const unsigned char* text = sqlite3_column_text(st, i);
        row.push_back(text == nullptr ? "NULL" : reinterpret_cast<const char*>(text));
      }
      out.push_back(row);
    }
    sqlite3_finalize(st);
    return out;
  }
  /// The one value of `sql`.
  std::string value(const std::string& sql) const {
    const auto r = rows(sql);
    if (r.size() != 1 || r[0].size() != 1) {
      ADD_FAILURE() << sql << ": expected one value, got " << r.size() << " row(s)";
      return "";
    }
    return r[0][0];
  }
  /// The exact double of `sql` (NaN when NULL).
  double real(const std::string& sql) const {
    sqlite3_stmt* st = nullptr;
    double v = std::nan("");
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL)
      v = sqlite3_column_double(st, 0);
    sqlite3_finalize(st);
    return v;
  }

 private:
  sqlite3* db_ = nullptr;
};

/// What one fixed task outcome stores.
struct Outcome {
  std::string status;
  double time_s;
  bool sr;
  std::optional<double> length, smoothness, jerk;
  std::optional<int64_t> waypoints;
};

/// The results file: the synthetic suite (tabletop and box, two problems each) and two eval
/// runs with fixed rows, plus an eval run without results and a diversity-study run.
struct ResultsFixture {
  std::string path;
  SuiteInfo suite;
  std::vector<int64_t> problems;  ///< suite order
  std::vector<std::string> families;
  std::map<std::string, int64_t> eval_run;  ///< label -> eval_runs.id
};

// fmp-100: success, success, success, collision; rrtc: success, success, timeout, timeout.
Outcome outcomeOf(const std::string& planner, size_t k) {
  const double kd = static_cast<double>(k);
  const double t = (planner == "fmp-100" ? 0.25 : 1.5) + 0.125 * kd;
  const double c = 2.0 + 0.5 * kd + (planner == "rrtc" ? 1.0 : 0.0);
  const bool box = k >= 2;
  if (!box || (planner == "fmp-100" && k == 2))
    return {
        "success", t, true, c, 0.0625 * (1 + kd), 0.03125 * (1 + kd), static_cast<int64_t>(21 + k)};
  if (planner == "fmp-100") return {"collision", t, false, c, 0.5, 0.25, 40};
  return {"timeout", 5.0, false, std::nullopt, std::nullopt, std::nullopt, std::nullopt};
}

ResultsFixture makeResults(const std::string& path) {
  ResultsFixture f;
  f.path = path;
  f.suite = test::makeSyntheticSuite(path);
  db::Database db = db::Database::open(path);
  {
    db::Statement st = db.prepare(
        "SELECT sp.problem_id, p.family FROM suite_problems sp JOIN problems p ON p.id = "
        "sp.problem_id WHERE sp.suite_id = ?1 ORDER BY sp.position");
    st.bind(1, f.suite.id);
    while (st.step()) {
      f.problems.push_back(st.columnInt64(0));
      f.families.push_back(st.columnText(1));
    }
  }
  const std::string machine =
      R"({"machine": {"host": "testhost", "cpu": "Test CPU", "hardware_threads": 2, "os": "Linux"}})";
  const int64_t run = db::beginRun(db, {"eval", 7, machine, "test"});
  auto addEvalRun = [&](const std::string& label, const std::string& settings) {
    db::Statement st = db.prepare(
        "INSERT INTO eval_runs (run_id, suite_hash, planner, settings_json, started_at, suite_id, "
        "config_hash) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
    st.bind(1, run);
    st.bind(2, f.suite.hash);
    st.bind(3, label);
    st.bind(4, settings);
    st.bind(5, "2024-05-01T12:00:0" + std::to_string(f.eval_run.size()) + ".000Z");
    st.bind(6, f.suite.id);
    st.bind(7, "hash-" + label);
    st.run();
    f.eval_run[label] = db.lastInsertId();
  };
  addEvalRun("fmp-100", R"({"planner": "fmp-100", "seed": 7, "study": "table",
                           "task_timeout_s": 60.0})");
  addEvalRun("rrtc", R"({"planner": "rrtc", "seed": 7, "study": "table", "task_timeout_s": 60.0,
                        "time_limit_s": 5.0})");
  addEvalRun("bitstar", R"({"planner": "bitstar", "seed": 7, "study": "table"})");  // no rows
  addEvalRun("fmp-10", R"({"planner": "fmp-10", "seed": 7, "study": "diversity"})");
  for (const std::string planner : {"fmp-100", "rrtc"}) {
    for (size_t k = 0; k < f.problems.size(); ++k) {
      const Outcome o = outcomeOf(planner, k);
      db::EvalResultRow row;
      row.eval_run_id = f.eval_run[planner];
      row.problem_id = f.problems[k];
      row.status = o.status;
      row.time_s = o.time_s;
      row.success_5cm = o.sr;
      row.success_1cm = o.sr && k == 0;
      row.length_rad = o.length;
      row.smoothness = o.smoothness;
      row.jerk = o.jerk;
      row.candidates_checked = planner == "fmp-100" ? static_cast<int64_t>(k + 1) : 0;
      if (o.waypoints) {
        row.waypoints = o.waypoints;
        row.min_clearance_m = 0.0078125 * static_cast<double>(k + 1);
        row.min_self_clearance_m = 0.1;
        row.max_step_rad = 0.12;
        row.goal_distance_rad = o.sr ? 0.0 : 0.375;
      }
      row.run_id = run;
      db::insertEvalResult(db, row);
    }
  }
  // A diversity run's stray result must not be exported either.
  db::EvalResultRow stray;
  stray.eval_run_id = f.eval_run["fmp-10"];
  stray.problem_id = f.problems[0];
  stray.status = "success";
  stray.run_id = run;
  db::insertEvalResult(db, stray);
  db::endRun(db, run, "done");
  return f;
}

std::string runsOf(const std::string& planner, const std::string& family) {
  return "FROM runs r JOIN plannerConfigs c ON c.id = r.plannerid JOIN experiments x ON x.id = "
         "r.experimentid JOIN fmp_runs f ON f.runid = r.id WHERE c.name = '" +
         planner + "' AND x.name = '" + family + "'";
}

TEST(OmplBenchmarkTest, OneExperimentPerFamilyAndOneRunPerResult) {
  test::TempDir dir;
  const ResultsFixture f = makeResults(dir.file("res.db"));
  ASSERT_EQ(f.problems.size(), 4u);
  OmplBenchmarkSettings s;
  s.results_path = f.path;
  s.out_path = dir.file("bench.db");
  const OmplBenchmarkExport dut = exportOmplBenchmark(s);
  // Families in suite order: the first member's family comes first.
  const std::vector<std::string> want_names = {f.families[0], f.families[2]};
  ASSERT_NE(want_names[0], want_names[1]);
  EXPECT_EQ(dut.experiments, want_names);
  EXPECT_EQ(dut.planner_configs, 2);  // bitstar has no rows, fmp-10 is a diversity run
  EXPECT_EQ(dut.runs, 8);

  ForeignFile out(s.out_path);
  EXPECT_EQ(out.rows("SELECT name FROM experiments ORDER BY id"),
            (std::vector<std::vector<std::string>>{{want_names[0]}, {want_names[1]}}));
  EXPECT_EQ(out.rows("SELECT name FROM plannerConfigs ORDER BY id"),
            (std::vector<std::vector<std::string>>{{"fmp-100"}, {"rrtc"}}));
  EXPECT_EQ(out.value("SELECT count(*) FROM runs"), "8");
  for (const std::string planner : {"fmp-100", "rrtc"})
    for (const std::string& family : want_names)
      EXPECT_EQ(out.value("SELECT count(*) " + runsOf(planner, family)), "2")
          << planner << " on " << family;
  // The experiment row: runs per planner, the tighter time limit of each planner (the largest
  // over the planners), the eval seed, fmp's version, the machine.
  const auto x = out.rows(
      "SELECT runcount, timelimit, memorylimit, seed, version, hostname, cpuinfo, date, totaltime "
      "FROM experiments WHERE name = '" +
      want_names[1] + "'");
  ASSERT_EQ(x.size(), 1u);
  EXPECT_EQ(x[0][0], "2");
  EXPECT_EQ(std::stod(x[0][1]), 60.0);
  EXPECT_EQ(std::stod(x[0][2]), 0.0);
  EXPECT_EQ(x[0][3], "7");
  EXPECT_EQ(x[0][4], std::string("fmp ") + codeVersion());
  EXPECT_EQ(x[0][5], db::hostName());
  EXPECT_EQ(x[0][6], "Test CPU (2 hardware threads), Linux");
  EXPECT_EQ(x[0][7], "2024-05-01T12:00:00.000Z");
  // fmp-100 at 0.5 + 0.625 s, rrtc at 5 + 5 s on the second family.
  EXPECT_DOUBLE_EQ(std::stod(x[0][8]), 0.5 + 0.625 + 10.0);

  // Exact values of given rows: fmp-100's first task, fmp-100's collision, rrtc's timeout.
  const std::string p0 = std::to_string(f.problems[0]), p3 = std::to_string(f.problems[3]);
  const std::string first = runsOf("fmp-100", want_names[0]) + " AND f.problem_id = " + p0;
  EXPECT_EQ(out.real("SELECT r.time " + first), 0.25);
  EXPECT_EQ(out.value("SELECT r.solved " + first), "1");
  EXPECT_EQ(out.value("SELECT r.solved_strict " + first), "1");
  EXPECT_EQ(out.value("SELECT r.status " + first), "6");
  EXPECT_EQ(out.value("SELECT r.approximate_solution " + first), "0");
  EXPECT_EQ(out.value("SELECT r.correct_solution " + first), "1");
  EXPECT_EQ(out.real("SELECT r.solution_length " + first), 2.0);
  EXPECT_EQ(out.real("SELECT r.solution_smoothness " + first), 0.0625);
  EXPECT_EQ(out.real("SELECT r.solution_jerk " + first), 0.03125);
  EXPECT_EQ(out.real("SELECT r.solution_clearance " + first), 0.0078125);
  EXPECT_EQ(out.value("SELECT r.solution_segments " + first), "20");  // 21 waypoints
  EXPECT_EQ(out.real("SELECT r.solution_difference " + first), 0.0);
  EXPECT_EQ(out.value("SELECT r.candidates_checked " + first), "1");
  EXPECT_EQ(out.value("SELECT f.fmp_status " + first), "success");

  const std::string hit = runsOf("fmp-100", want_names[1]) + " AND f.problem_id = " + p3;
  EXPECT_EQ(out.real("SELECT r.time " + hit), 0.25 + 0.375);
  EXPECT_EQ(out.value("SELECT r.solved " + hit), "0");
  EXPECT_EQ(out.value("SELECT r.status " + hit), "10");
  EXPECT_EQ(out.value("SELECT r.correct_solution " + hit), "0");
  EXPECT_EQ(out.value("SELECT r.approximate_solution " + hit), "NULL");
  EXPECT_EQ(out.real("SELECT r.solution_length " + hit), 3.5);
  EXPECT_EQ(out.real("SELECT r.solution_difference " + hit), 0.375);
  EXPECT_EQ(out.value("SELECT f.fmp_status " + hit), "collision");

  const std::string late = runsOf("rrtc", want_names[1]) + " AND f.problem_id = " + p3;
  EXPECT_EQ(out.real("SELECT r.time " + late), 5.0);
  EXPECT_EQ(out.value("SELECT r.solved " + late), "0");
  EXPECT_EQ(out.value("SELECT r.status " + late), "4");
  EXPECT_EQ(out.value("SELECT r.solution_length " + late), "NULL");
  EXPECT_EQ(out.value("SELECT r.solution_smoothness " + late), "NULL");
  EXPECT_EQ(out.value("SELECT r.correct_solution " + late), "NULL");

  // fmp_runs names each run's source row.
  db::Database res = db::Database::open(f.path, db::OpenMode::ReadOnly);
  db::Statement src =
      res.prepare("SELECT id FROM eval_results WHERE eval_run_id = ?1 AND problem_id = ?2");
  src.bind(1, f.eval_run.at("rrtc"));
  src.bind(2, f.problems[3]);
  ASSERT_TRUE(src.step());
  EXPECT_EQ(out.value("SELECT f.result_id " + late), std::to_string(src.columnInt64(0)));

  // SR per planner over both families, through the view the OMPL script makes: fmp-100 3/4 first.
  const auto best = out.rows(
      "SELECT c.name, b.avg_solved FROM bestPlannerConfigs b JOIN plannerConfigs c ON c.id = "
      "b.plannerid");
  ASSERT_EQ(best.size(), 2u);
  EXPECT_EQ(best[0][0], "fmp-100");
  EXPECT_DOUBLE_EQ(std::stod(best[0][1]), 0.75);
  EXPECT_DOUBLE_EQ(std::stod(best[1][1]), 0.5);
  EXPECT_EQ(out.value("SELECT count(*) FROM bestPlannerConfigsPerExperiment"), "4");
  EXPECT_EQ(out.value("SELECT count(*) FROM progress"), "0");
}

TEST(OmplBenchmarkTest, TablesAndColumnsAreTheOnesOmplWrites) {
  test::TempDir dir;
  const ResultsFixture f = makeResults(dir.file("res.db"));
  OmplBenchmarkSettings s;
  s.results_path = f.path;
  s.out_path = dir.file("bench.db");
  exportOmplBenchmark(s);
  ForeignFile out(s.out_path);
  using Rows = std::vector<std::vector<std::string>>;
  EXPECT_EQ(out.rows("SELECT name, type FROM pragma_table_info('experiments') ORDER BY cid"),
            (Rows{{"id", "INTEGER"},
                  {"name", "VARCHAR(512)"},
                  {"totaltime", "REAL"},
                  {"timelimit", "REAL"},
                  {"memorylimit", "REAL"},
                  {"runcount", "INTEGER"},
                  {"version", "VARCHAR(128)"},
                  {"hostname", "VARCHAR(1024)"},
                  {"cpuinfo", "TEXT"},
                  {"date", "DATETIME"},
                  {"seed", "VARCHAR(24)"},
                  {"setup", "TEXT"}}));
  EXPECT_EQ(out.rows("SELECT name, type FROM pragma_table_info('plannerConfigs') ORDER BY cid"),
            (Rows{{"id", "INTEGER"}, {"name", "VARCHAR(512)"}, {"settings", "TEXT"}}));
  EXPECT_EQ(out.rows("SELECT name, type FROM pragma_table_info('enums') ORDER BY cid"),
            (Rows{{"name", "VARCHAR(512)"}, {"value", "INTEGER"}, {"description", "TEXT"}}));
  EXPECT_EQ(out.rows("SELECT name, type FROM pragma_table_info('progress') ORDER BY cid"),
            (Rows{{"runid", "INTEGER"}, {"time", "REAL"}}));
  // runs: id, experimentid, plannerid first (Planner Arena skips them), then the properties.
  const Rows runs = out.rows("SELECT name, type FROM pragma_table_info('runs') ORDER BY cid");
  ASSERT_GE(runs.size(), 8u);
  EXPECT_EQ(runs[0], (std::vector<std::string>{"id", "INTEGER"}));
  EXPECT_EQ(runs[1], (std::vector<std::string>{"experimentid", "INTEGER"}));
  EXPECT_EQ(runs[2], (std::vector<std::string>{"plannerid", "INTEGER"}));
  std::map<std::string, std::string> type;
  for (const auto& r : runs) type[r[0]] = r[1];
  EXPECT_EQ(type["time"], "REAL");
  EXPECT_EQ(type["solved"], "BOOLEAN");
  EXPECT_EQ(type["status"], "ENUM");
  EXPECT_EQ(type["approximate_solution"], "BOOLEAN");
  EXPECT_EQ(type["correct_solution"], "BOOLEAN");
  EXPECT_EQ(type["solution_length"], "REAL");
  EXPECT_EQ(type["solution_smoothness"], "REAL");
  EXPECT_EQ(type["solution_clearance"], "REAL");
  EXPECT_EQ(type["solution_segments"], "INTEGER");
  EXPECT_EQ(type["solution_difference"], "REAL");
  EXPECT_EQ(type["solution_jerk"], "REAL");
  // Every run property has a type Planner Arena plots.
  for (size_t i = 3; i < runs.size(); ++i)
    EXPECT_TRUE(runs[i][1] == "REAL" || runs[i][1] == "BOOLEAN" || runs[i][1] == "ENUM" ||
                runs[i][1] == "INTEGER")
        << runs[i][0] << " " << runs[i][1];
  // The status enum: OMPL's values with OMPL's descriptions, contiguous from 0, then fmp's 10.
  const Rows status = out.rows(
      "SELECT value, description FROM enums WHERE name = 'status' "
      "ORDER BY value");
  ASSERT_EQ(status.size(), omplStatusDescriptions().size());
  for (size_t i = 0; i < status.size(); ++i) EXPECT_EQ(status[i][0], std::to_string(i));
  EXPECT_EQ(status[0][1], "Unknown status");
  EXPECT_EQ(status[4][1], "Timeout");
  EXPECT_EQ(status[5][1], "Approximate solution");
  EXPECT_EQ(status[6][1], "Exact solution");
  EXPECT_EQ(status[7][1], "Crash");
  EXPECT_EQ(status[10][1], "Invalid solution");
  EXPECT_EQ(out.value("SELECT count(*) FROM enums WHERE name <> 'status'"), "0");
  // Not an fmp database: fmp's wrapper refuses it for writing, and nothing else is in it.
  EXPECT_EQ(out.value("PRAGMA application_id"), "0");
  EXPECT_EQ(
      out.rows("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE "
               "'sqlite_%' ORDER BY name"),
      (Rows{{"enums"}, {"experiments"}, {"fmp_runs"}, {"plannerConfigs"}, {"progress"}, {"runs"}}));
}

TEST(OmplBenchmarkTest, StatusMappingIsOneToOne) {
  const std::vector<TaskStatus> all = {TaskStatus::Success,   TaskStatus::NoPath,
                                       TaskStatus::Collision, TaskStatus::GoalMissed,
                                       TaskStatus::Timeout,   TaskStatus::Error};
  std::map<int, TaskStatus> seen;
  for (TaskStatus s : all) {
    const int v = omplStatusValue(s);
    ASSERT_GE(v, 0);
    ASSERT_LT(v, static_cast<int>(omplStatusDescriptions().size()));
    EXPECT_TRUE(seen.emplace(v, s).second) << taskStatusName(s) << " shares value " << v;
  }
  EXPECT_EQ(omplStatusDescriptions()[omplStatusValue(TaskStatus::Success)], "Exact solution");
  EXPECT_EQ(omplStatusDescriptions()[omplStatusValue(TaskStatus::GoalMissed)],
            "Approximate solution");
  EXPECT_EQ(omplStatusDescriptions()[omplStatusValue(TaskStatus::Timeout)], "Timeout");
  EXPECT_EQ(omplStatusDescriptions()[omplStatusValue(TaskStatus::Error)], "Crash");
}

TEST(OmplBenchmarkTest, AnExistingOutputIsRefusedUnlessOverwriteIsGiven) {
  test::TempDir dir;
  const ResultsFixture f = makeResults(dir.file("res.db"));
  OmplBenchmarkSettings s;
  s.results_path = f.path;
  s.out_path = dir.file("bench.db");
  {
    std::ofstream keep(s.out_path);
    keep << "keep me";
  }
  try {
    exportOmplBenchmark(s);
    ADD_FAILURE() << "an existing --out was overwritten";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(s.out_path + ": already exists"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(std::filesystem::file_size(s.out_path), 7u);  // untouched
  s.overwrite = true;
  EXPECT_EQ(exportOmplBenchmark(s).runs, 8);
  EXPECT_EQ(ForeignFile(s.out_path).value("SELECT count(*) FROM runs"), "8");
  // The results file itself is never a target, even with overwrite.
  s.out_path = f.path;
  EXPECT_THROW(exportOmplBenchmark(s), Error);
  EXPECT_EQ(db::Database::open(f.path, db::OpenMode::ReadOnly).schemaVersion(), db::kSchemaVersion);
}

/// The files in `dir` whose name starts with `stem`: the output and any partial one beside it.
std::vector<std::string> outputsIn(const std::string& dir, const std::string& stem) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(stem, 0) == 0) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(OmplBenchmarkTest, ResultsWithoutEvalRunsAreRefusedAndWriteNothing) {
  test::TempDir dir;
  const std::string results = dir.file("empty.db");
  test::makeSyntheticSuite(results);  // a suite, but no eval run
  OmplBenchmarkSettings s;
  s.results_path = results;
  s.out_path = dir.file("bench.db");
  try {
    exportOmplBenchmark(s);
    ADD_FAILURE() << "a results file without eval runs was exported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(results + ": no eval results to export"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(outputsIn(dir.file(""), "bench.db"), std::vector<std::string>{});
  s.results_path = dir.file("missing.db");
  EXPECT_THROW(exportOmplBenchmark(s), Error);
  EXPECT_EQ(outputsIn(dir.file(""), "bench.db"), std::vector<std::string>{});
}

TEST(OmplBenchmarkTest, AnOutputInAMissingFolderIsRefusedByName) {
  test::TempDir dir;
  const ResultsFixture f = makeResults(dir.file("res.db"));
  OmplBenchmarkSettings s;
  s.results_path = f.path;
  s.out_path = dir.file("no/such/bench.db");
  try {
    exportOmplBenchmark(s);
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(s.out_path + ": no such directory"), std::string::npos)
        << e.what();
  }
}

TEST(OmplBenchmarkTest, AnUnknownStatusNamesTheRowAndWritesNothing) {
  test::TempDir dir;
  const ResultsFixture f = makeResults(dir.file("res.db"));
  int64_t id = 0;
  {
    db::Database db = db::Database::open(f.path);
    db::Statement st = db.prepare("SELECT max(id) FROM eval_results WHERE eval_run_id = ?1");
    st.bind(1, f.eval_run.at("rrtc"));
    ASSERT_TRUE(st.step());
    id = st.columnInt64(0);
    db.exec("UPDATE eval_results SET status = 'lost' WHERE id = " + std::to_string(id));
  }
  OmplBenchmarkSettings s;
  s.results_path = f.path;
  s.out_path = dir.file("bench.db");
  try {
    exportOmplBenchmark(s);
    ADD_FAILURE() << "an unknown status was exported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(f.path + ": eval_results row " + std::to_string(id) +
                                         ": unknown status 'lost'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(outputsIn(dir.file(""), "bench.db"), std::vector<std::string>{});
}

}  // namespace
}  // namespace fmp::evaluator
