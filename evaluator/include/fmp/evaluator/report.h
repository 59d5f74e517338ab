// `fmp report`: a Markdown report (paper Table I blocks, diversity, sweeps, plots) from a results
// db.
#pragma once

#include <string>
#include <vector>

namespace fmp::evaluator {

struct ReportSettings {
  std::string results_path;
  std::string out_dir{"report"};
  std::string plot_script;        ///< scripts/plot_results.py; "" = no plots
  std::string python{"python3"};  ///< interpreter with matplotlib (Debian's python3-matplotlib)
  /// Viewer pages (`fmp view`) of this many tasks, most informative first: the failures of the
  /// planner with the best SR, then the tasks most planners failed. Written under <out_dir>/views/.
  int views{0};
};

struct ReportResult {
  std::string markdown_path;       ///< <out_dir>/report.md
  std::vector<std::string> plots;  ///< PNG files written
  std::string plot_message;        ///< why plots are missing, when they are
  std::vector<std::string> views;  ///< index.html of each viewer page written
};

/// Writes `<out_dir>/report.md` (and plots via the script). Every number in it comes from an
/// SQL query over the stored rows that the report prints beside it, so `fmp db query` on the
/// results file reproduces it. Throws fmp::Error when the file has no eval results.
ReportResult writeReport(const ReportSettings& settings);

}  // namespace fmp::evaluator
