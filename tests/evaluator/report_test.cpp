// The Markdown report: Table I blocks with the best value in bold, SQL that reproduces them.
#include "fmp/evaluator/report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/database.h"
#include "fmp/db/inspect.h"
#include "fmp/evaluator/evaluate.h"

namespace fmp::evaluator {
namespace {

class FixedPlanner : public Planner {
 public:
  explicit FixedPlanner(bool detour) : detour_(detour) {}
  PlannerOutput plan(const Task& task, TaskWorld&) override {
    PlannerOutput out;
    out.outcome = PlanOutcome::Path;
    out.path = test::line(task.start, task.goal, 30);
    if (detour_) {
      // Longer: there and back on joint 5 first (still free in the empty scene).
      Eigen::VectorXd side = task.start;
      side[5] += 0.5;
      JointPath p = test::line(task.start, side, 5);
      for (const Eigen::VectorXd& q : test::line(side, task.goal, 30)) p.push_back(q);
      out.path = p;
    }
    return out;
  }

 private:
  bool detour_;
};

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ReportTest, TableBlocksBoldTheBestValueAndPrintTheirSql) {
  test::TempDir dir;
  const std::string suite = dir.file("suite.db"), results = dir.file("res.db");
  test::makeSyntheticSuite(suite);
  EvalSettings s;
  s.suite_path = suite;
  s.results_path = results;
  PlannerSpec direct, detour;
  direct.kind = "direct";
  detour.kind = "detour";
  s.planners = {direct, detour};
  runEvaluation(
      s, test::ur5e(),
      [](const PlannerSpec& p, const PlannerConfig&, WorkerResources&) -> std::unique_ptr<Planner> {
        return std::make_unique<FixedPlanner>(p.kind == "detour");
      });
  ReportSettings rs;
  rs.results_path = results;
  rs.out_dir = dir.file("report");
  const ReportResult r = writeReport(rs);
  const std::string md = readFile(r.markdown_path);
  EXPECT_NE(md.find("Suite `tiny`"), std::string::npos);
  EXPECT_NE(md.find("### C (rad) ↓"), std::string::npos);
  // Both succeed on the empty tabletop scene and fail on the wall: SR ties at 100 / 0, bold on
  // both.
  EXPECT_NE(md.find("| tabletop | **100.0**% | **100.0**% |"), std::string::npos) << md;
  // The direct line is shorter: its C is the bold one (2.4 rad on joint 0 for the first problem).
  const size_t c_block = md.find("### C (rad)");
  const size_t c_row = md.find("| tabletop |", c_block);
  const std::string row = md.substr(c_row, md.find('\n', c_row) - c_row);
  // Columns are ordered by label: detour, direct.
  EXPECT_NE(md.find("| family | detour | direct |", c_block), std::string::npos);
  EXPECT_EQ(row.find("| tabletop | **"), std::string::npos) << row;
  EXPECT_NE(row.find("| **"), std::string::npos) << row;         // the direct (second) cell
  EXPECT_EQ(std::count(row.begin(), row.end(), '*'), 4) << row;  // exactly one bold cell
  // The SQL printed under a block reproduces its numbers.
  const size_t sql_at = md.find("```sql\n", c_block) + 7;
  const std::string sql = md.substr(sql_at, md.find(";\n```", sql_at) - sql_at);
  db::Database db = db::Database::open(results, db::OpenMode::ReadOnly);
  std::ostringstream out;
  // tabletop, box and all × 2 planners (box has no successes: n = 0, shown as –).
  EXPECT_EQ(db::runQuery(db, sql, db::QueryFormat::Csv, out), 6);
  // v_table1 holds exactly the numbers the report prints.
  std::string unbolded = row;
  unbolded.erase(std::remove(unbolded.begin(), unbolded.end(), '*'), unbolded.end());
  db::Statement cells = db.prepare(
      "SELECT printf('%.2f ± %.2f', c_mean, c_std), printf('%.1f%%', sr_pct) FROM v_table1 "
      "WHERE family = 'tabletop' ORDER BY planner");
  int seen = 0;
  while (cells.step()) {
    ++seen;
    EXPECT_NE(unbolded.find(" " + cells.columnText(0) + " |"), std::string::npos)
        << unbolded << " lacks " << cells.columnText(0);
    EXPECT_EQ(cells.columnText(1), "100.0%");
  }
  EXPECT_EQ(seen, 2);
  // Why the wall tasks fail: both lines first touch the wall, 2 tasks each, no self contact.
  const size_t why = md.find("### Why tasks fail");
  ASSERT_NE(why, std::string::npos) << md;
  const size_t direct_row = md.find("| direct | 2 | 2 (0) | 0 | ", why);
  ASSERT_NE(direct_row, std::string::npos) << md.substr(why);
  EXPECT_NE(md.substr(direct_row, md.find('\n', direct_row) - direct_row).find("`wall` 2"),
            std::string::npos)
      << md.substr(why);
  // Header: machine, metric definitions.
  EXPECT_NE(md.find("**Machines**"), std::string::npos);
  EXPECT_NE(md.find("**Metric definitions**"), std::string::npos);
}

TEST(ReportTest, EmptyResultsAreRefused) {
  test::TempDir dir;
  const std::string path = dir.file("empty.db");
  { db::Database db = db::Database::open(path); }
  ReportSettings rs;
  rs.results_path = path;
  rs.out_dir = dir.file("r");
  EXPECT_THROW(writeReport(rs), Error);
}

}  // namespace
}  // namespace fmp::evaluator
