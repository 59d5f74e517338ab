// External planners (fmp.evaluate's Python policies): candidates from a source, judged as fmp-N's.
#include "fmp/evaluator/external_planner.h"

#include <gtest/gtest.h>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/evaluator/evaluate.h"

namespace fmp::evaluator {
namespace {

int64_t count(db::Database& db, const std::string& sql) {
  db::Statement st = db.prepare(sql);
  st.step();
  return st.columnInt64(0);
}

/// Factory of external planners whose source is `source`.
PlannerFactory externalFactory(CandidateSource source) {
  return [source](const PlannerSpec& spec, const PlannerConfig& config,
                  WorkerResources& worker) -> std::unique_ptr<Planner> {
    return makeExternalPlanner(spec, config, worker.robot->dof(), source);
  };
}

/// Two candidates a task: one that misses the goal (its tool turns to 23° off), then the straight
/// line.
std::vector<JointPath> lines(const Task& task, nlohmann::json& details) {
  JointPath miss = test::line(task.start, task.goal, 60);
  for (size_t t = 0; t < miss.size(); ++t) miss[t][5] += 0.4 * static_cast<double>(t) / 60.0;
  details["policy_note"] = "two lines";
  return {miss, test::line(task.start, task.goal, 60)};
}

class ExternalPlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    test::makeSyntheticSuite(suite_path_);
    settings_.suite_path = suite_path_;
    settings_.results_path = results_path_;
    settings_.isolation = WorkerIsolation::Threads;
    settings_.planners = {externalPlannerSpec("lines", 2, {{"kind", "test"}})};
  }
  test::TempDir dir_;
  std::string suite_path_ = dir_.file("suite.db");
  std::string results_path_ = dir_.file("results.db");
  EvalSettings settings_;
};

TEST_F(ExternalPlannerTest, CandidatesAreChosenAndJudgedAsFmpNs) {
  const EvalReport r = runEvaluation(settings_, test::ur5e(), externalFactory(lines));
  ASSERT_EQ(r.runs.size(), 1u);
  EXPECT_EQ(r.runs[0].label, "lines-2");
  // The free tabletop's line is chosen (candidate 1: the first misses the goal); the wall's is
  // the least costly goal-reaching candidate, and Bullet finds it in collision.
  EXPECT_EQ(r.runs[0].by_status.at("success"), 2);
  EXPECT_EQ(r.runs[0].by_status.at("collision"), 2);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM eval_results r JOIN problems p ON p.id = r.problem_id "
                  "WHERE p.family = 'tabletop' AND r.status = 'success' AND "
                  "json_extract(r.details_json, '$.chosen') = 1 AND "
                  "json_extract(r.details_json, '$.policy_note') = 'two lines' AND "
                  "json_extract(r.details_json, '$.source_s') >= 0"),
            2);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM eval_runs WHERE planner = 'lines-2' AND "
                  "json_extract(settings_json, '$.kind') = 'external' AND "
                  "json_extract(settings_json, '$.policy_settings.kind') = 'test' AND "
                  "json_extract(settings_json, '$.candidates') = 2 AND model_id IS NULL"),
            1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM trajectories WHERE planner = 'lines-2'"), 4);
}

TEST_F(ExternalPlannerTest, ItsSettingsAreInTheHashAndAResumeAddsNoRow) {
  runEvaluation(settings_, test::ur5e(), externalFactory(lines));
  EvalReport r = runEvaluation(settings_, test::ur5e(), externalFactory(lines));
  EXPECT_EQ(r.runs[0].pending, 0);
  settings_.planners = {externalPlannerSpec("lines", 2, {{"kind", "other"}})};
  r = runEvaluation(settings_, test::ur5e(), externalFactory(lines));
  EXPECT_EQ(r.runs[0].pending, 4);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_runs"), 2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 8);
  EXPECT_EQ(count(db, "SELECT count(DISTINCT eval_run_id || '-' || problem_id) FROM eval_results"),
            8);
}

TEST_F(ExternalPlannerTest, StopOnErrorThrowsAndWritesNoRowForTheFailedTask) {
  settings_.stop_on_error = true;
  int calls = 0;
  const CandidateSource failing = [&calls](const Task& task, nlohmann::json& details) {
    if (++calls == 3) throw Error("policy bug on purpose");
    return lines(task, details);
  };
  EXPECT_THROW(
      {
        try {
          runEvaluation(settings_, test::ur5e(), externalFactory(failing));
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("policy bug on purpose"), std::string::npos);
          throw;
        }
      },
      Error);
  {
    db::Database db = db::Database::open(results_path_);
    EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 2);
    EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE status = 'error'"), 0);
    EXPECT_EQ(count(db, "SELECT count(*) FROM runs WHERE kind = 'eval' AND status = 'failed'"), 1);
  }
  const EvalReport r = runEvaluation(settings_, test::ur5e(), externalFactory(lines));
  EXPECT_EQ(r.runs[0].pending, 2);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 4);
}

TEST(ExternalPlannerSpecTest, NamesOfBuiltinPlannersAndOddCharactersAreRefused) {
  EXPECT_EQ(externalPlannerSpec("my_policy.v2", 100).label(), "my_policy.v2-100");
  PlannerSpec s = externalPlannerSpec("mine", 4);
  s.goal_completion = false;
  s.selection = Selection::MinCost;
  s.checker = CheckerKind::Bullet;
  EXPECT_EQ(s.label(), "mine-4@truncated+min-cost@bullet");
  for (const std::string name : {"rrtc", "expert", "fmp-3", "fmp", "gmm-2"})
    EXPECT_THROW(externalPlannerSpec(name, 1), Error) << name;
  try {
    externalPlannerSpec("my policy", 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("character ' '"), std::string::npos) << e.what();
  }
  EXPECT_THROW(externalPlannerSpec("", 1), Error);
  EXPECT_THROW(externalPlannerSpec("mine", 0), Error);
  EXPECT_THROW(externalPlannerSpec("mine", 1, nlohmann::json::array()), Error);
}

TEST(CheckCandidatesTest, ShapesAndStartsAreChecked) {
  Task task;
  task.start = test::start();
  task.goal = test::goal();
  std::vector<JointPath> none;
  EXPECT_THROW(checkCandidates(none, task, 6), Error);
  std::vector<JointPath> ok{test::line(task.start, task.goal, 5)};
  ok[0][0][1] += 5e-5;  // float32 rounding of the start is accepted and set exact
  checkCandidates(ok, task, 6);
  EXPECT_EQ(ok[0][0], task.start);
  std::vector<JointPath> short_dof{{Eigen::VectorXd::Zero(5)}};
  try {
    checkCandidates(short_dof, task, 6);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("candidate 0, waypoint 0: 5 joint values"),
              std::string::npos)
        << e.what();
  }
  std::vector<JointPath> off{test::line(task.goal, task.start, 5)};
  try {
    checkCandidates(off, task, 6);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("candidate 0 starts 2.4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fmp::evaluator
