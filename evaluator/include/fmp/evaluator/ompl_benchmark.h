// `fmp export ompl-benchmark`: an fmp results file as an OMPL benchmark database (Planner Arena).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fmp/evaluator/metrics.h"

namespace fmp::evaluator {

/// What `exportOmplBenchmark` reads and where it writes.
struct OmplBenchmarkSettings {
  std::string results_path;  ///< an fmp results file (`fmp eval --results`); opened read-only
  std::string out_path;      ///< the OMPL benchmark database to write
  /// Replace an existing `out_path`. When false an existing file is refused and left as it is.
  bool overwrite{false};
};

/// What one export wrote.
struct OmplBenchmarkExport {
  std::string out_path;
  std::vector<std::string> experiments;  ///< experiment names, in id order (one per suite family)
  int planner_configs{0};                ///< one per exported eval run
  int64_t runs{0};                       ///< one per exported eval_results row
};

/// The `status` enum the export writes: OMPL's `PlannerStatus` values 0..9 with OMPL's own
/// descriptions (8 "Abort" and 9 "Infeasible" as OMPL 1.6 names them), then value 10,
/// "Invalid solution", which fmp adds for a returned path that Bullet found in collision or
/// outside the joint limits. Index = enum value.
const std::vector<std::string>& omplStatusDescriptions();

/// The `status` value of one fmp task outcome (the one mapping table): success = Exact solution,
/// goal_missed = Approximate solution, timeout = Timeout, no_path = Abort, error = Crash,
/// collision = Invalid solution.
int omplStatusValue(TaskStatus status);

/// Writes `settings.out_path` as an OMPL benchmark database, the SQLite schema
/// `ompl_benchmark_statistics.py` (benchmark log format 0.2+) produces and Planner Arena reads:
/// `experiments` (one per suite and family of the table-study eval runs; named by the family,
/// or `suite/family` when the file holds several suites), `plannerConfigs` (one per eval run:
/// its label and settings JSON), `runs` (one per eval_results row: time, solved, status,
/// solution length/smoothness/clearance... see evaluator/README.md), an empty `progress`,
/// `enums` (`status`), the views `bestPlannerConfigsPerExperiment` and `bestPlannerConfigs`,
/// and `fmp_runs` (each run's fmp result, problem and eval run ids and fmp status).
///
/// The file is written under a temporary name beside `out_path` and renamed at the end, so a
/// failure leaves nothing behind. Throws fmp::Error naming the file: an existing `out_path`
/// without `overwrite`, `out_path` naming the results file, a results file that is not an fmp
/// database at this build's schema or holds no eval results, an unknown status in a row.
OmplBenchmarkExport exportOmplBenchmark(const OmplBenchmarkSettings& settings);

}  // namespace fmp::evaluator
