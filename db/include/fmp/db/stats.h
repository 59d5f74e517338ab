// Back-end of `fmp db stats`: row counts and metric distributions of a dataset.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fmp::db {

class Database;

/// Summary of a list of values. With n == 0 every other field is NaN.
struct Distribution {
  int64_t n = 0;
  double mean = 0.0;
  double std = 0.0;  ///< population standard deviation (divides by n, like numpy.std)
  double min = 0.0;
  double p50 = 0.0;  ///< percentiles interpolate linearly between order statistics, at
  double p95 = 0.0;  ///< rank p * (n - 1) (numpy.percentile's default "linear" method)
  double max = 0.0;
};

/// Distribution of `values` (order irrelevant; the vector is taken by value and sorted).
/// NaNs are not expected (NULL columns are left out before).
Distribution distributionOf(std::vector<double> values);

/// Metric distributions over a set of successful trajectories; NULL metrics are left out of
/// their distribution, so the n's can differ.
struct TrajectoryMetrics {
  Distribution time_s;      ///< planning time, s
  Distribution length_rad;  ///< C = sum ||q_{t+1} - q_t||, rad
  Distribution smoothness;  ///< S, rad/step^2
  Distribution jerk;        ///< J, rad/step^3
  Distribution waypoints;   ///< waypoint count T (rows of waypoints_shape)
};

/// What `fmp db stats` reports. Count maps are keyed by the column's value and hold only
/// values that occur. Trajectories take their family from their problem.
struct DatasetStats {
  std::string path;  ///< the database file
  int64_t runs = 0;
  int64_t scenes = 0;
  int64_t problems = 0;
  int64_t trajectories = 0;
  std::map<std::string, int64_t> scenes_by_family;
  std::map<std::string, int64_t> problems_by_family;
  std::map<std::string, int64_t> problems_by_split;
  std::map<std::string, int64_t> trajectories_by_family;
  std::map<std::string, int64_t> successes_by_family;  ///< trajectories with status 'success'
  std::map<std::string, int64_t> trajectories_by_planner;
  std::map<std::string, int64_t> trajectories_by_status;
  /// Over trajectories with status 'success', per problem family.
  std::map<std::string, TrajectoryMetrics> success_by_family;
  /// Over every trajectory with status 'success'.
  TrajectoryMetrics success_all;
};

/// Reads the counts and distributions; works on read-only handles. Throws fmp::Error (naming the
/// file) when a query fails.
DatasetStats computeStats(Database& db);

/// Prints `stats` as aligned plain-text tables (counts, then one metric table per family);
/// empty distributions print "-".
void printStats(const DatasetStats& stats, std::ostream& out);

/// `stats` as JSON, with the field names above: {"path", "counts": {"runs", "scenes",
/// "problems", "trajectories"}, "scenes_by_family": {value: n}, ... "trajectories_by_status",
/// "success": {"all": {metric: distribution}, "by_family": {family: {metric: distribution}}}};
/// a distribution is {"n", "mean", "std", "min", "p50", "p95", "max"}, NaN written as null.
nlohmann::json statsToJson(const DatasetStats& stats);

}  // namespace fmp::db
