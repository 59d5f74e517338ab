// Resumable expert batch jobs over a shard: worker threads, one row per problem, progress.
#pragma once

#include <functional>
#include <map>
#include <string>

#include "fmp/core/robot_model.h"
#include "fmp/expert/expert.h"

namespace fmp::expert {

struct BatchSettings {
  std::string db_path;
  ExpertSettings expert;
  int workers{1};   ///< threads, each with its own collision world
  int limit{0};     ///< at most this many problems this run (0 = all pending)
};

struct BatchReport {
  int pending{0};      ///< problems without a row for these settings when the run started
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
