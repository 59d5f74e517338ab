// computeStats / printStats / statsToJson: what `fmp db stats` reports about a dataset.
#include "fmp/db/stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>

#include "fmp/core/error.h"
#include "fmp/db/database.h"

namespace fmp::db {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int64_t count(Database& db, const std::string& table) {
  Statement statement = db.prepare("SELECT count(*) FROM " + table);
  statement.step();
  return statement.columnInt64(0);
}

std::map<std::string, int64_t> countBy(Database& db, const std::string& sql) {
  std::map<std::string, int64_t> counts;
  Statement statement = db.prepare(sql);
  while (statement.step()) {
    const std::string key = statement.columnIsNull(0) ? "NULL" : statement.columnText(0);
    counts[key] += statement.columnInt64(1);
  }
  return counts;
}

// Linear interpolation at rank p * (n - 1) of sorted values (numpy's default).
double percentile(const std::vector<double>& sorted, double p) {
  const double rank = p * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<size_t>(std::floor(rank));
  const size_t above = std::min(below + 1, sorted.size() - 1);
  const double fraction = rank - static_cast<double>(below);
  return sorted[below] + fraction * (sorted[above] - sorted[below]);
}

// Value lists of one group of successful trajectories.
struct MetricValues {
  std::vector<double> time_s, length_rad, smoothness, jerk, waypoints;

  TrajectoryMetrics summarize() const {
    return {distributionOf(time_s), distributionOf(length_rad), distributionOf(smoothness),
            distributionOf(jerk), distributionOf(waypoints)};
  }
};

void addValue(const Statement& row, int column, std::vector<double>& values) {
  if (!row.columnIsNull(column)) values.push_back(row.columnDouble(column));
}

std::string formatNumber(double value) {
  if (std::isnan(value)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", value);
  return buf;
}

// Header, a rule, then rows; the first column left-aligned, the others right-aligned.
void printTable(std::ostream& out, const std::vector<std::string>& header,
                const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> widths(header.size(), 0);
  const auto widen = [&widths](const std::vector<std::string>& cells) {
    for (size_t i = 0; i < cells.size() && i < widths.size(); ++i) {
      widths[i] = std::max(widths[i], cells[i].size());
    }
  };
  widen(header);
  for (const auto& row : rows) widen(row);
  const auto line = [&](const std::vector<std::string>& cells) {
    std::string text;
    for (size_t i = 0; i < widths.size(); ++i) {
      const std::string cell = i < cells.size() ? cells[i] : "";
      const std::string pad(widths[i] - cell.size(), ' ');
      if (i > 0) text += "  ";
      text += i == 0 ? cell + pad : pad + cell;
    }
    while (!text.empty() && text.back() == ' ') text.pop_back();
    out << "  " << text << "\n";
  };
  line(header);
  std::vector<std::string> rule;
  for (size_t width : widths) rule.emplace_back(width, '-');
  line(rule);
  for (const auto& row : rows) line(row);
}

void printCounts(std::ostream& out, const std::string& title, const std::string& key,
                 const std::map<std::string, int64_t>& counts) {
  out << "\n" << title << "\n";
  if (counts.empty()) {
    out << "  (none)\n";
    return;
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto& [value, n] : counts) rows.push_back({value, std::to_string(n)});
  printTable(out, {key, "rows"}, rows);
}

void printMetrics(std::ostream& out, const std::string& title, const TrajectoryMetrics& metrics) {
  out << "\n" << title << "\n";
  const std::pair<const char*, const Distribution*> named[] = {{"time_s", &metrics.time_s},
                                                               {"length_rad", &metrics.length_rad},
                                                               {"smoothness", &metrics.smoothness},
                                                               {"jerk", &metrics.jerk},
                                                               {"waypoints", &metrics.waypoints}};
  std::vector<std::vector<std::string>> rows;
  for (const auto& [name, d] : named) {
    rows.push_back({name, std::to_string(d->n), formatNumber(d->mean), formatNumber(d->std),
                    formatNumber(d->min), formatNumber(d->p50), formatNumber(d->p95),
                    formatNumber(d->max)});
  }
  printTable(out, {"metric", "n", "mean", "std", "min", "p50", "p95", "max"}, rows);
}

nlohmann::json numberOrNull(double value) {
  return std::isnan(value) ? nlohmann::json(nullptr) : nlohmann::json(value);
}

nlohmann::json distributionToJson(const Distribution& d) {
  return {{"n", d.n},
          {"mean", numberOrNull(d.mean)},
          {"std", numberOrNull(d.std)},
          {"min", numberOrNull(d.min)},
          {"p50", numberOrNull(d.p50)},
          {"p95", numberOrNull(d.p95)},
          {"max", numberOrNull(d.max)}};
}

nlohmann::json metricsToJson(const TrajectoryMetrics& m) {
  return {{"time_s", distributionToJson(m.time_s)},
          {"length_rad", distributionToJson(m.length_rad)},
          {"smoothness", distributionToJson(m.smoothness)},
          {"jerk", distributionToJson(m.jerk)},
          {"waypoints", distributionToJson(m.waypoints)}};
}

}  // namespace

Distribution distributionOf(std::vector<double> values) {
  Distribution d;
  d.n = static_cast<int64_t>(values.size());
  if (values.empty()) {
    d.mean = d.std = d.min = d.p50 = d.p95 = d.max = kNaN;
    return d;
  }
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values) sum += v;
  d.mean = sum / n;
  double squares = 0.0;  // two passes: no cancellation for large means
  for (double v : values) squares += (v - d.mean) * (v - d.mean);
  d.std = std::sqrt(squares / n);
  d.min = values.front();
  d.max = values.back();
  d.p50 = percentile(values, 0.50);
  d.p95 = percentile(values, 0.95);
  return d;
}

DatasetStats computeStats(Database& db) {
  DatasetStats stats;
  stats.path = db.path();
  stats.runs = count(db, "runs");
  stats.scenes = count(db, "scenes");
  stats.problems = count(db, "problems");
  stats.trajectories = count(db, "trajectories");
  stats.scenes_by_family = countBy(db, "SELECT family, count(*) FROM scenes GROUP BY family");
  stats.problems_by_family = countBy(db, "SELECT family, count(*) FROM problems GROUP BY family");
  stats.problems_by_split = countBy(db, "SELECT split, count(*) FROM problems GROUP BY split");
  stats.trajectories_by_family = countBy(
      db,
      "SELECT p.family, count(*) FROM trajectories AS t JOIN problems AS p ON p.id = t.problem_id "
      "GROUP BY p.family");
  stats.successes_by_family = countBy(
      db,
      "SELECT p.family, count(*) FROM trajectories AS t JOIN problems AS p ON p.id = t.problem_id "
      "WHERE t.status = 'success' GROUP BY p.family");
  stats.trajectories_by_planner =
      countBy(db, "SELECT planner, count(*) FROM trajectories GROUP BY planner");
  stats.trajectories_by_status =
      countBy(db, "SELECT status, count(*) FROM trajectories GROUP BY status");

  std::map<std::string, MetricValues> by_family;
  MetricValues all;
  Statement rows = db.prepare(
      "SELECT p.family, t.time_s, t.length_rad, t.smoothness, t.jerk, "
      "json_extract(t.waypoints_shape, '$[0]') FROM trajectories AS t "
      "JOIN problems AS p ON p.id = t.problem_id WHERE t.status = 'success'");
  while (rows.step()) {
    MetricValues& family = by_family[rows.columnText(0)];
    for (MetricValues* values : {&family, &all}) {
      addValue(rows, 1, values->time_s);
      addValue(rows, 2, values->length_rad);
      addValue(rows, 3, values->smoothness);
      addValue(rows, 4, values->jerk);
      addValue(rows, 5, values->waypoints);
    }
  }
  for (const auto& [family, values] : by_family) {
    stats.success_by_family[family] = values.summarize();
  }
  stats.success_all = all.summarize();
  return stats;
}

void printStats(const DatasetStats& stats, std::ostream& out) {
  out << stats.path << ": " << stats.runs << " runs, " << stats.scenes << " scenes, "
      << stats.problems << " problems, " << stats.trajectories << " trajectories\n";

  std::vector<std::string> families;
  for (const auto* counts :
       {&stats.scenes_by_family, &stats.problems_by_family, &stats.trajectories_by_family}) {
    for (const auto& entry : *counts) families.push_back(entry.first);
  }
  std::sort(families.begin(), families.end());
  families.erase(std::unique(families.begin(), families.end()), families.end());
  out << "\nby family\n";
  if (families.empty()) {
    out << "  (none)\n";
  } else {
    const auto get = [](const std::map<std::string, int64_t>& counts, const std::string& key) {
      const auto it = counts.find(key);
      return std::to_string(it == counts.end() ? 0 : it->second);
    };
    std::vector<std::vector<std::string>> rows;
    for (const std::string& family : families) {
      rows.push_back(
          {family, get(stats.scenes_by_family, family), get(stats.problems_by_family, family),
           get(stats.trajectories_by_family, family), get(stats.successes_by_family, family)});
    }
    printTable(out, {"family", "scenes", "problems", "trajectories", "success"}, rows);
  }
  printCounts(out, "problems by split", "split", stats.problems_by_split);
  printCounts(out, "trajectories by planner", "planner", stats.trajectories_by_planner);
  printCounts(out, "trajectories by status", "status", stats.trajectories_by_status);
  for (const auto& [family, metrics] : stats.success_by_family) {
    printMetrics(out, "successful trajectories, family " + family, metrics);
  }
  if (stats.success_by_family.size() != 1) {
    printMetrics(out, "successful trajectories, all families", stats.success_all);
  }
}

nlohmann::json statsToJson(const DatasetStats& stats) {
  nlohmann::json by_family = nlohmann::json::object();
  for (const auto& [family, metrics] : stats.success_by_family) {
    by_family[family] = metricsToJson(metrics);
  }
  return {{"path", stats.path},
          {"counts",
           {{"runs", stats.runs},
            {"scenes", stats.scenes},
            {"problems", stats.problems},
            {"trajectories", stats.trajectories}}},
          {"scenes_by_family", stats.scenes_by_family},
          {"problems_by_family", stats.problems_by_family},
          {"problems_by_split", stats.problems_by_split},
          {"trajectories_by_family", stats.trajectories_by_family},
          {"successes_by_family", stats.successes_by_family},
          {"trajectories_by_planner", stats.trajectories_by_planner},
          {"trajectories_by_status", stats.trajectories_by_status},
          {"success", {{"all", metricsToJson(stats.success_all)}, {"by_family", by_family}}}};
}

}  // namespace fmp::db
