// `fmp eval`: planners × suite tasks on worker processes, resumable, one result row per task.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/core/job_runner.h"
#include "fmp/core/robot_model.h"
#include "fmp/evaluator/metrics.h"
#include "fmp/evaluator/planners.h"

namespace fmp::evaluator {

struct EvalSettings {
  std::string suite_path;  ///< database holding the suite (from fmp suite make)
  std::string suite;       ///< suite name or hash; "" = the only suite in the file
  /// Results database; the suite's rows are copied into it first (db merge), so it is
  /// self-contained. "" = write into the suite file itself.
  std::string results_path;
  std::vector<PlannerSpec> planners;  ///< one eval run each (sweeps already expanded)
  PlannerConfig planner;
  MetricSettings metrics;  ///< max_step_rad <= 0: the model's step bound, else 0.12
  int workers{1};          ///< workers, each with its own collision worlds and planners
  /// Processes (default): a worker that crashes or hangs costs its task an `error` row, and
  /// Ipopt (the expert planner) solves in parallel. Threads: one process.
  WorkerIsolation isolation{WorkerIsolation::Processes};
  /// A worker process with no answer this long after taking a task is killed and the task
  /// recorded as `timeout` (0 = taskDeadline(task_timeout_s): 10 % over it, at least 1 s).
  /// Thread isolation cannot stop a planner; the task is then only labelled after the fact.
  double hard_deadline_s{0.0};
  uint64_t seed{1};  ///< task seeds derive from (seed, problem id)
  /// A task whose planning time exceeds this is recorded as `timeout`; with worker processes it
  /// is stopped at hard_deadline_s.
  double task_timeout_s{60.0};
  int limit{0};  ///< at most this many pending tasks per planner this call (0 = all)
  /// A task with an `error` row (the planner threw, its worker crashed or hung) runs again on a
  /// later call until it has failed this often; its row is then final unless `retry_errors`.
  int error_attempts{2};
  bool retry_errors{false};  ///< rerun every task whose row is `error`, however often it failed
  /// A task whose planner threw stops the run: runEvaluation throws fmp::Error with the message
  /// and writes no row for it (the rows before it stay, so a later call resumes there). For
  /// front ends whose planner is the caller's own code (fmp.evaluate's Python policy), where
  /// an exception is a bug to show rather than an outcome to store. Off: an `error` row.
  bool stop_on_error{false};
  int diversity_queries{
      0};  ///< also run the diversity study on this many tasks (one per family first)
  bool diversity_only{false};
  int torch_threads{0};    ///< 0 = hardware threads / workers (at least 1)
  bool store_paths{true};  ///< store each chosen path as a trajectories row
  std::string note;        ///< e.g. the command line
};

/// The evaluator's default hard deadline for a task timeout: 10 % over it, at least 1 s over.
double taskDeadline(double task_timeout_s);

/// The matrix-product threads of each policy worker: `requested` when > 0, else the hardware
/// threads shared among the workers (at least 1).
int torchThreadsFor(int requested, int hardware_threads, int workers);

struct PlannerRunReport {
  std::string label;
  bool diversity{false};
  int64_t eval_run_id{0};
  int tasks{0};    ///< tasks in the suite
  int pending{0};  ///< without a result when this call started (retried error rows included)
  int retried{0};  ///< of which tasks whose earlier row was `error`
  int processed{0};
  std::map<std::string, int> by_status;
  /// Tasks whose path the sphere screen passed and Bullet rejected (0 for a conservative model).
  int screen_rejected{0};
};

struct EvalReport {
  int64_t run_id{0};
  std::string results_path;
  std::string suite_hash;
  int suite_tasks{0};
  std::vector<PlannerRunReport> runs;
  double seconds{0.0};
};

struct EvalProgressInfo {
  int done{0};
  int total{0};
  int successes{0};
  std::string label;  ///< planner of the result just written
};
using EvalProgress = std::function<void(const EvalProgressInfo&)>;

/// Evaluates every planner on every task of the suite that has no result for that planner's
/// settings yet (resumable: an eval run is identified by suite, planner label and settings
/// hash; a task already stored is skipped, so a killed run continues without duplicates).
/// Each result row is written in its own transaction by one writer; a planner that throws on a
/// task is recorded as `error` and the run goes on. Throws fmp::Error for a missing or modified
/// suite, a suite made for another robot, or a model that cannot be loaded.
EvalReport runEvaluation(const EvalSettings& settings, const RobotModel& robot,
                         const PlannerFactory& factory = makeBuiltinPlanner,
                         const EvalProgress& progress = nullptr);

/// The machine this process runs on: host, CPU model, hardware threads, OS (for report headers).
nlohmann::json machineInfo();

}  // namespace fmp::evaluator
