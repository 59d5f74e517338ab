// Resumable expert batch jobs over a shard: worker processes, one writer, one row per problem,
// progress.
#pragma once

#include <functional>
#include <map>
#include <string>

#include "fmp/core/job_runner.h"
#include "fmp/core/robot_model.h"
#include "fmp/expert/expert.h"

namespace fmp::expert {

struct BatchSettings {
  std::string db_path;
  ExpertSettings expert;
  int workers{1};  ///< workers, each with its own collision worlds and Ipopt
  /// Processes (default): one MUMPS and one BLAS thread per worker, solves in parallel, a crash
  /// or hang costs its problem an `error` row. Threads: Ipopt solves take turns (one MUMPS).
  WorkerIsolation isolation{WorkerIsolation::Processes};
  /// A worker process with no answer this long after taking a problem is killed and the problem
  /// stored as `error` (0 = twice the problem budget + 10 s).
  double hard_deadline_s{0.0};
  int limit{0};  ///< at most this many problems this run (0 = all pending)

  double hardDeadline() const;
};

struct BatchReport {
  int pending{0};  ///< problems without a row for these settings when the run started
  int processed{0};
  std::map<std::string, int> by_status;
  std::map<std::string, int> by_source;  ///< successes by ExpertResult::source
  double seconds{0.0};
  double plan_s{0.0}, simplify_s{0.0}, optimize_s{0.0}, verify_s{0.0};  ///< summed over problems
  int screen_rejected{0};  ///< candidates the sphere screen passed and Bullet rejected
  int64_t run_id{0};
};

/// (processed, total, successes so far).
using BatchProgress = std::function<void(int, int, int)>;

/// Solves every problem of the shard that has no trajectory row for these settings (planner
/// "expert", settings hash) and writes one row per problem — successes with waypoints, failures
/// with their status — each in its own transaction, so a killed job loses only problems in
/// flight and a restart redoes exactly those. A problem that throws is stored as status "error"
/// and the batch goes on. Throws fmp::Error when the shard's robot is not `robot`.
BatchReport runExpertBatch(const BatchSettings& settings, const RobotModel& robot,
                           const BatchProgress& progress = nullptr);

}  // namespace fmp::expert
