// One job runner for every batch stage (expert, eval): W workers, one writer, crash-isolated
// processes.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fmp {

/// Where the workers run.
enum class WorkerIsolation {
  /// Forked worker processes: each has its own MUMPS, Bullet and BLAS state, so solves run in
  /// parallel, and a worker that crashes or hangs costs only its job.
  Processes,
  /// Threads of this process (no isolation: a crash ends the run; Ipopt solves share one lock).
  Threads,
};

/// "processes" / "threads".
const char* workerIsolationName(WorkerIsolation isolation);
/// Parses "processes" / "threads"; throws fmp::Error naming `where` and the value otherwise.
WorkerIsolation parseWorkerIsolation(const std::string& text,
                                     const std::string& where = "--isolation");

struct JobRunnerOptions {
  int workers{1};
  WorkerIsolation isolation{WorkerIsolation::Processes};
  /// Processes only: a worker that has not answered this long after it took a job is killed
  /// (SIGKILL), the job fails with that reason and a fresh worker takes the next job (0 = never).
  double hard_deadline_s{0.0};
};

/// The hard deadline to use: `given_s` when > 0, else twice the per-job budget + 10 s.
double hardDeadlineOrDefault(double given_s, double budget_s);

/// What one job produced: the worker's answer, or why there is none.
struct JobOutcome {
  bool ok{false};
  nlohmann::json result;  ///< the job function's value (when ok)
  /// Why not ok: the exception's message, "worker process died: signal 11 (Segmentation fault)",
  /// "worker process killed: no answer 25 s after it took the job (hard deadline)", ...
  std::string failure;
  bool deadline{false};  ///< not ok because the worker was killed at the hard deadline
};

/// One worker's job function: job index -> result (doubles round-trip exactly between processes).
using JobFunction = std::function<nlohmann::json(size_t job)>;
/// Makes one worker's job function; called once per worker inside the worker (the thread, or the
/// forked process, where it builds that worker's collision worlds, planners, models). A throw
/// fails each job that worker takes, with the message.
using WorkerFactory = std::function<JobFunction(int worker)>;
/// Receives every job's outcome, on the calling thread, in completion order.
using JobWriter = std::function<void(size_t job, JobOutcome&& outcome)>;

/// Runs jobs 0 .. jobs-1 on the workers, handing out the next job to whichever worker is free
/// (so jobs sorted by scene keep each worker's scene loaded). `write` is called exactly once per
/// job. When `write` throws, the workers are stopped (threads after their current job, processes
/// killed) and joined, and the exception propagates. Worker processes ignore SIGINT, SIGTERM,
/// SIGHUP, SIGUSR1 and SIGUSR2 (signals to the whole group are the parent's to handle) and die
/// with the parent. Throws fmp::Error for workers < 1 or a
/// failing fork/pipe. Processes are forked from this process: call it with no other threads of
/// your own running, and have the factory build everything a worker mutates.
void runJobs(size_t jobs, const JobRunnerOptions& options, const WorkerFactory& make_worker,
             const JobWriter& write);

/// A joint path as a job result: an array of waypoints, each an array of doubles.
nlohmann::json jointPathToJson(const std::vector<Eigen::VectorXd>& path);
/// The inverse of jointPathToJson; throws nlohmann::json's exceptions for another shape.
std::vector<Eigen::VectorXd> jointPathFromJson(const nlohmann::json& json);

}  // namespace fmp
