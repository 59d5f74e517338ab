// The evaluation runner with test planners: statuses, crash recording, resume without duplicates.
#include "fmp/evaluator/evaluate.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <thread>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/inspect.h"

namespace fmp::evaluator {
namespace {

int64_t count(db::Database& db, const std::string& sql) {
  db::Statement st = db.prepare(sql);
  st.step();
  return st.columnInt64(0);
}

/// Straight joint-space line start -> goal; `throw_on` problem ids throw; `sleep_ms` per task.
class LinePlanner : public Planner {
 public:
  LinePlanner(std::set<int64_t> throw_on, int sleep_ms)
      : throw_on_(std::move(throw_on)), sleep_ms_(sleep_ms) {}
  PlannerOutput plan(const Task& task, TaskWorld&) override {
    if (sleep_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    if (throw_on_.count(task.problem_id)) throw Error("planner crashed on purpose");
    PlannerOutput out;
    out.outcome = PlanOutcome::Path;
    out.path = test::line(task.start, task.goal, 30);
    return out;
  }
  std::vector<JointPath> sampleCandidates(const Task& task, double& sample_s) override {
    sample_s = 0.001;
    JointPath a = test::line(task.start, task.goal, 30), b = a;
    for (Eigen::VectorXd& q : b) q[5] += 0.4;  // 23° about the tool axis: misses the goal
    return {a, b, a};
  }

 private:
  std::set<int64_t> throw_on_;
  int sleep_ms_;
};

class NoPathPlanner : public Planner {
 public:
  PlannerOutput plan(const Task&, TaskWorld&) override { return {}; }
};

/// Crashes its worker process (SIGSEGV) on one problem; a straight line elsewhere.
class SegfaultPlanner : public LinePlanner {
 public:
  explicit SegfaultPlanner(int64_t crash_on) : LinePlanner({}, 0), crash_on_(crash_on) {}
  PlannerOutput plan(const Task& task, TaskWorld& world) override {
    if (task.problem_id == crash_on_) ::raise(SIGSEGV);
    return LinePlanner::plan(task, world);
  }

 private:
  int64_t crash_on_;
};

PlannerSpec spec(const std::string& kind) {
  PlannerSpec s;
  s.kind = kind;
  return s;
}

/// Sleeps `seconds` on one problem (a planner that ignores every budget); a straight line
/// elsewhere.
class SleepyPlanner : public LinePlanner {
 public:
  SleepyPlanner(int64_t sleep_on, double seconds)
      : LinePlanner({}, 0), sleep_on_(sleep_on), seconds_(seconds) {}
  PlannerOutput plan(const Task& task, TaskWorld& world) override {
    if (task.problem_id == sleep_on_)
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds_));
    return LinePlanner::plan(task, world);
  }

 private:
  int64_t sleep_on_;
  double seconds_;
};

/// "line", "crashy" (throws on the first task), "none" (never finds a path), "slow" (50 ms),
/// "segv" (crashes its process on the first task), "sleepy" (sleeps 20 s on the first task).
PlannerFactory testFactory(int64_t crash_problem) {
  return [crash_problem](const PlannerSpec& s, const PlannerConfig&,
                         WorkerResources&) -> std::unique_ptr<Planner> {
    if (s.kind == "line") return std::make_unique<LinePlanner>(std::set<int64_t>{}, 0);
    if (s.kind == "crashy")
      return std::make_unique<LinePlanner>(std::set<int64_t>{crash_problem}, 0);
    if (s.kind == "slow") return std::make_unique<LinePlanner>(std::set<int64_t>{}, 50);
    if (s.kind == "none") return std::make_unique<NoPathPlanner>();
    if (s.kind == "segv") return std::make_unique<SegfaultPlanner>(crash_problem);
    if (s.kind == "sleepy") return std::make_unique<SleepyPlanner>(crash_problem, 20.0);
    throw Error("unknown test planner " + s.kind);
  };
}

class EvaluateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    suite_ = test::makeSyntheticSuite(suite_path_);
    db::Database db = db::Database::open(suite_path_);
    first_problem_ = suiteTasks(db, suite_.id).front().problem_id;
    settings_.suite_path = suite_path_;
    settings_.results_path = results_path_;
    settings_.workers = 2;
  }
  test::TempDir dir_;
  std::string suite_path_ = dir_.file("suite.db");
  std::string results_path_ = dir_.file("results.db");
  SuiteInfo suite_;
  int64_t first_problem_{0};
  EvalSettings settings_;
};

TEST_F(EvaluateTest, StatusesAreRecordedAndACrashingTaskDoesNotStopTheRun) {
  settings_.planners = {spec("line"), spec("crashy"), spec("none")};
  const EvalReport r = runEvaluation(settings_, test::ur5e(), testFactory(first_problem_));
  ASSERT_EQ(r.runs.size(), 3u);
  EXPECT_EQ(r.suite_tasks, 4);
  db::Database db = db::Database::open(results_path_);
  // The results file is self-contained: suite, problems, scenes copied; every foreign key resolves.
  EXPECT_TRUE(db::check(db).ok);
  EXPECT_EQ(count(db, "SELECT count(*) FROM suites WHERE hash = '" + suite_.hash + "'"), 1);
  const std::string line = std::to_string(r.runs[0].eval_run_id),
                    crashy = std::to_string(r.runs[1].eval_run_id),
                    none = std::to_string(r.runs[2].eval_run_id);
  // The straight line succeeds in the empty tabletop scene and hits the wall in the box scene.
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM eval_results r JOIN problems p ON p.id = r.problem_id "
                  "WHERE eval_run_id = " +
                      line +
                      " AND p.family = 'tabletop' AND status = 'success' AND success_5cm = 1 AND "
                      "success_1cm = 1"),
            2);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM eval_results r JOIN problems p ON p.id = r.problem_id "
                  "WHERE eval_run_id = " +
                      line + " AND p.family = 'box' AND status = 'collision' AND success_5cm = 0"),
            2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE eval_run_id = " + crashy), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE eval_run_id = " + crashy +
                          " AND status = 'error' AND json_extract(details_json, '$.error') = "
                          "'planner crashed on purpose'"),
            1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE eval_run_id = " + none +
                          " AND status = 'no_path' AND length_rad IS NULL"),
            4);
  // Metrics and provenance on the successful rows.
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM eval_results WHERE status = 'success' AND time_s >= 0 AND "
                  "length_rad > 2.0 "
                  "AND trajectory_id IS NOT NULL AND run_id = " +
                      std::to_string(r.run_id)),
            3);  // 2 line + 1 crashy (its other tabletop task)
  EXPECT_EQ(count(db, "SELECT count(*) FROM runs WHERE kind = 'eval' AND status = 'done'"), 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_runs WHERE ended_at IS NOT NULL"), 3);
}

TEST_F(EvaluateTest, AWorkerProcessThatCrashesCostsOneErrorRow) {
  settings_.planners = {spec("segv")};
  const EvalReport r = runEvaluation(settings_, test::ur5e(), testFactory(first_problem_));
  EXPECT_EQ(r.runs[0].processed, 4);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(
      count(db,
            "SELECT count(*) FROM eval_results WHERE status = 'error' AND problem_id = " +
                std::to_string(first_problem_) +
                // signal 11; signal 6 or exit code 1 where AddressSanitizer catches the fault
                " AND json_extract(details_json, '$.error') IN ('worker process died (signal 11 "
                "(Segmentation fault))', "
                "'worker process died (signal 6 (Aborted))', 'worker process died (exit code 1)')"),
      1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE status != 'error'"), 3);
  EXPECT_EQ(count(db, "SELECT count(*) FROM runs WHERE kind = 'eval' AND status = 'done'"), 1);
}

TEST_F(EvaluateTest, ATaskPastItsTimeoutIsStoppedAtTheDeadlineAndRecordedTimeout) {
  settings_.planners = {spec("sleepy")};
  settings_.task_timeout_s = 0.5;  // stopped at 0.5 + 1 s (10 % is less than the 1 s minimum)
  EXPECT_DOUBLE_EQ(taskDeadline(0.5), 1.5);
  EXPECT_DOUBLE_EQ(taskDeadline(60), 66);
  const auto t0 = std::chrono::steady_clock::now();
  const EvalReport r = runEvaluation(settings_, test::ur5e(), testFactory(first_problem_));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(wall, 15.0);  // the planner sleeps 20 s: it was stopped, not waited for
  EXPECT_EQ(r.runs[0].processed, 4);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM eval_results WHERE status = 'timeout' AND time_s = 1.5 AND "
                  "problem_id = " +
                      std::to_string(first_problem_) +
                      " AND json_extract(details_json, '$.error') LIKE '%hard deadline%'"),
            1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE status IN ('success', 'collision')"),
            3);
  // A timeout is final: a resumed run has nothing left.
  EXPECT_EQ(runEvaluation(settings_, test::ur5e(), testFactory(first_problem_)).runs[0].pending, 0);
}

TEST_F(EvaluateTest, ACrashedTaskRunsAgainOnceThenOnlyWithRetryErrors) {
  settings_.planners = {spec("segv")};
  const std::string crashed =
      "SELECT count(*) FROM eval_results WHERE status = 'error' AND problem_id = " +
      std::to_string(first_problem_) + " AND json_extract(details_json, '$.error_attempts') = ";
  EXPECT_EQ(runEvaluation(settings_, test::ur5e(), testFactory(first_problem_)).runs[0].pending, 4);
  {
    db::Database db = db::Database::open(results_path_);
    EXPECT_EQ(count(db, crashed + "1"), 1);
  }
  // Resumed: the crashed task (only) runs again; its new error row replaces the old one.
  EvalReport again = runEvaluation(settings_, test::ur5e(), testFactory(first_problem_));
  EXPECT_EQ(again.runs[0].pending, 1);
  EXPECT_EQ(again.runs[0].retried, 1);
  {
    db::Database db = db::Database::open(results_path_);
    EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 4);
    EXPECT_EQ(count(db, crashed + "2"), 1);
  }
  // Twice crashed: final, unless --retry-errors.
  EXPECT_EQ(runEvaluation(settings_, test::ur5e(), testFactory(first_problem_)).runs[0].pending, 0);
  settings_.retry_errors = true;
  again = runEvaluation(settings_, test::ur5e(), testFactory(first_problem_));
  EXPECT_EQ(again.runs[0].pending, 1);
  // The planner is fixed (it no longer crashes on that problem): the error row becomes a result.
  again = runEvaluation(settings_, test::ur5e(), testFactory(-1));
  EXPECT_EQ(again.runs[0].processed, 1);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results WHERE status = 'error'"), 0);
  EXPECT_TRUE(db::check(db).ok);
}

TEST_F(EvaluateTest, ThreadsAndProcessesWriteTheSameRows) {
  settings_.planners = {spec("line"), spec("none")};
  runEvaluation(settings_, test::ur5e(), testFactory(0));
  const std::string threads_path = dir_.file("threads.db");
  EvalSettings threads = settings_;
  threads.results_path = threads_path;
  threads.isolation = WorkerIsolation::Threads;
  runEvaluation(threads, test::ur5e(), testFactory(0));
  const std::string rows =
      "SELECT group_concat(planner || ':' || r.problem_id || ':' || status || ':' || "
      "ifnull(printf('%.17g', length_rad), '-') || ':' || "
      "ifnull(printf('%.17g', min_clearance_m), '-'), ';') FROM (SELECT * FROM eval_results ORDER "
      "BY eval_run_id, problem_id) r "
      "JOIN eval_runs e ON e.id = r.eval_run_id";
  db::Database a = db::Database::open(results_path_), b = db::Database::open(threads_path);
  db::Statement sa = a.prepare(rows), sb = b.prepare(rows);
  ASSERT_TRUE(sa.step() && sb.step());
  EXPECT_FALSE(sa.columnText(0).empty());
  EXPECT_EQ(sa.columnText(0), sb.columnText(0));
}

TEST_F(EvaluateTest, ResumedEvaluationAddsExactlyTheMissingRows) {
  settings_.planners = {spec("line")};
  settings_.limit = 1;
  EvalReport r = runEvaluation(settings_, test::ur5e(), testFactory(0));
  EXPECT_EQ(r.runs[0].processed, 1);
  settings_.limit = 0;
  r = runEvaluation(settings_, test::ur5e(), testFactory(0));
  EXPECT_EQ(r.runs[0].pending, 3);
  r = runEvaluation(settings_, test::ur5e(), testFactory(0));
  EXPECT_EQ(r.runs[0].pending, 0);
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_runs"), 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 4);
  EXPECT_EQ(count(db, "SELECT count(DISTINCT problem_id) FROM eval_results"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM suites"), 1);  // the suite is copied once
  EXPECT_EQ(count(db, "SELECT count(DISTINCT run_id) FROM eval_results"), 2);
  // Other settings are another eval run of the same planner.
  settings_.seed = 2;
  r = runEvaluation(settings_, test::ur5e(), testFactory(0));
  EXPECT_EQ(r.runs[0].pending, 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_runs"), 2);
}

TEST_F(EvaluateTest, KilledEvaluationContinuesWithoutDuplicates) {
  settings_.planners = {spec("slow"), spec("line")};
  settings_.workers = 1;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      runEvaluation(settings_, test::ur5e(), testFactory(0));
    } catch (...) {
    }
    _exit(0);
  }
  // Kill it once some but not all rows are written.
  int64_t rows = 0;
  for (int i = 0; i < 400 && rows < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!std::filesystem::exists(results_path_)) continue;
    try {
      db::Database db = db::Database::open(results_path_, db::OpenMode::ReadOnly);
      rows = count(db, "SELECT count(*) FROM eval_results");
    } catch (const Error&) {
    }
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_GE(rows, 2);
  {
    db::Database db = db::Database::open(results_path_);
    ASSERT_LT(count(db, "SELECT count(*) FROM eval_results"), 8);
    EXPECT_EQ(count(db, "SELECT count(*) FROM runs WHERE kind = 'eval' AND status = 'running'"), 1);
  }
  runEvaluation(settings_, test::ur5e(), testFactory(0));
  db::Database db = db::Database::open(results_path_);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 8);
  EXPECT_EQ(
      count(db, "SELECT count(*) FROM (SELECT DISTINCT eval_run_id, problem_id FROM eval_results)"),
      8);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_runs"), 2);
}

TEST_F(EvaluateTest, DiversityStudyStoresOneRowPerQuery) {
  PlannerSpec p = spec("fmp");
  p.candidates = 3;
  settings_.planners = {p};
  settings_.diversity_queries = 2;
  settings_.diversity_only = true;
  const PlannerFactory f = [](const PlannerSpec&, const PlannerConfig&,
                              WorkerResources&) -> std::unique_ptr<Planner> {
    return std::make_unique<LinePlanner>(std::set<int64_t>{}, 0);
  };
  const EvalReport r = runEvaluation(settings_, test::ur5e(), f);
  ASSERT_EQ(r.runs.size(), 1u);
  EXPECT_TRUE(r.runs[0].diversity);
  db::Database db = db::Database::open(results_path_);
  // One query per family (round robin): the empty tabletop (all 3 free) and the wall box (none
  // free).
  EXPECT_EQ(count(db, "SELECT count(*) FROM diversity_results"), 2);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM diversity_results d JOIN problems p ON p.id = d.problem_id "
                  "WHERE p.family = 'tabletop' AND candidates = 3 AND goal_reaching = 2 AND "
                  "collision_free = 3 AND both_ok = 2"),
            1);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM diversity_results d JOIN problems p ON p.id = d.problem_id "
                  "WHERE p.family = 'box' AND both_ok = 0"),
            1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM eval_results"), 0);
}

TEST_F(EvaluateTest, SuiteOfAnotherRobotOrModifiedSuiteIsRefused) {
  settings_.planners = {spec("line")};
  {
    db::Database db = db::Database::open(suite_path_);
    db.exec("DROP TRIGGER suite_problem_rows_immutable_update");
    db.exec("UPDATE problems SET seed = seed + 1 WHERE id = " + std::to_string(first_problem_));
    db.exec("UPDATE problems SET start = goal WHERE id = " + std::to_string(first_problem_));
  }
  try {
    runEvaluation(settings_, test::ur5e(), testFactory(0));
    FAIL() << "a modified suite was evaluated";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("was modified after it was made"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace fmp::evaluator
