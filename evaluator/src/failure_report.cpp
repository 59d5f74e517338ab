// The report's failure breakdown (see failure_report.h).
#include "failure_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fmp/db/blob.h"

namespace fmp::evaluator {
namespace {

Eigen::VectorXd pathAt(const Eigen::MatrixXd& p, double s) {
  const double x = s * static_cast<double>(p.rows() - 1);
  const Eigen::Index i = std::min<Eigen::Index>(static_cast<Eigen::Index>(x), p.rows() - 1);
  const Eigen::Index j = std::min<Eigen::Index>(i + 1, p.rows() - 1);
  const double w = x - static_cast<double>(i);
  return ((1 - w) * p.row(i) + w * p.row(j)).transpose();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double x = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(x);
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (x - static_cast<double>(i)) * (v[j] - v[i]);
}

std::string num(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

/// "name (count), ..." of the `top` most frequent names.
std::string topNames(const std::map<std::string, int>& counts, int top) {
  std::vector<std::pair<int, std::string>> v;
  for (const auto& [name, n] : counts) v.push_back({-n, name});
  std::sort(v.begin(), v.end());
  std::string out;
  for (size_t i = 0; i < v.size() && static_cast<int>(i) < top; ++i)
    out += (i ? ", " : "") + std::string("`") + v[i].second + "` " + std::to_string(-v[i].first);
  return out.empty() ? "–" : out;
}

}  // namespace

double meanPathDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, int points) {
  if (a.rows() == 0 || b.rows() == 0 || a.cols() != b.cols()) return std::nan("");
  double sum = 0;
  for (int k = 0; k < points; ++k) {
    const double s = points > 1 ? static_cast<double>(k) / (points - 1) : 0.0;
    sum += (pathAt(a, s) - pathAt(b, s)).norm();
  }
  return sum / points;
}

void writeFailureBreakdown(std::ostream& out, db::Database& db,
                           const std::vector<std::pair<int64_t, std::string>>& runs) {
  struct Breakdown {
    int failed{0}, collisions{0}, self{0}, recorded{0}, limits{0}, goal_missed{0}, other{0};
    std::map<std::string, int> links, others;
    std::vector<double> fraction, depth, goal_error_m, expert_rad;
  };
  std::vector<std::pair<std::string, Breakdown>> rows;
  db::Statement st = db.prepare(
      "SELECT r.status, r.details_json, t.waypoints, t.waypoints_shape, "
      "(SELECT e.waypoints FROM trajectories e WHERE e.problem_id = r.problem_id AND "
      "e.planner = 'expert' AND e.status = 'success' AND e.waypoints IS NOT NULL ORDER BY e.id "
      "LIMIT 1), (SELECT e.waypoints_shape FROM trajectories e WHERE e.problem_id = r.problem_id "
      "AND e.planner = 'expert' AND e.status = 'success' AND e.waypoints IS NOT NULL ORDER BY "
      "e.id LIMIT 1) FROM eval_results r LEFT JOIN trajectories t ON t.id = r.trajectory_id "
      "WHERE r.eval_run_id = ? AND r.status <> 'success'");
  for (const auto& [id, label] : runs) {
    Breakdown b;
    st.bind(1, id);
    while (st.step()) {
      ++b.failed;
      const std::string status = st.columnText(0);
      const nlohmann::json d = st.columnIsNull(1)
                                   ? nlohmann::json::object()
                                   : nlohmann::json::parse(st.columnText(1), nullptr, false);
      const std::string failure = d.is_object() ? d.value("failure", std::string()) : std::string();
      if (status == "collision" && failure.find("outside its limits") != std::string::npos) {
        ++b.limits;  // the judge counts a joint outside its limits as a collision
      } else if (status == "collision") {
        ++b.collisions;
        if (d.is_object() && d.contains("first_contact")) {
          const nlohmann::json& c = d["first_contact"];
          ++b.recorded;
          if (c.value("self", false)) ++b.self;
          ++b.links[c.value("link", std::string("?"))];
          ++b.others[c.value("other", std::string("?"))];
          b.fraction.push_back(c.value("fraction", 0.0));
          b.depth.push_back(c.value("depth_m", 0.0));
        }
      } else if (status == "goal_missed") {
        ++b.goal_missed;
        if (d.is_object() && d.contains("goal_error_m"))
          b.goal_error_m.push_back(d["goal_error_m"].get<double>());
      } else {
        ++b.other;
      }
      if (!st.columnIsNull(2) && !st.columnIsNull(4)) {
        const Eigen::MatrixXd mine =
            db::decodeF64Matrix(st.columnBlob(2), st.columnText(3), "trajectories.waypoints");
        const Eigen::MatrixXd expert =
            db::decodeF64Matrix(st.columnBlob(4), st.columnText(5), "trajectories.waypoints");
        b.expert_rad.push_back(meanPathDistance(mine, expert));
      }
    }
    st.reset();
    if (b.failed > 0) rows.push_back({label, std::move(b)});
  }
  if (rows.empty()) return;
  out << "\n### Why tasks fail\n\nPer failed task, the chosen path's first collision as Bullet "
         "finds it (waypoints first, then segments in path order; a joint outside its limits, "
         "which the judge also calls a collision, counted apart): the body of the deepest pair, "
         "what it touches, where along the path (0 = start, 1 = end: quartiles) and how deep. "
         "Goal misses by the end's distance to the goal. *To expert*: the mean joint distance "
         "(rad) of the failed paths to the `expert` path of the same problem, both resampled to "
         "50 points, where the results hold one.\n\n"
         "| planner | failed | collision (self) | outside limits | first-contact bodies | touching "
         "| position "
         "q25 / q50 / q75 | depth mm (median, max) | goal_missed (median error m) | other | to "
         "expert rad (median, n) |\n|---|---:|---:|---:|---|---|---|---|---|---:|---|\n";
  for (const auto& [label, b] : rows) {
    out << "| " << label << " | " << b.failed << " | " << b.collisions << " (" << b.self << ")"
        << (b.recorded < b.collisions
                ? ", " + std::to_string(b.collisions - b.recorded) + " not recorded"
                : "")
        << " | " << b.limits << " | " << topNames(b.links, 3) << " | " << topNames(b.others, 3)
        << " | " << num(quantile(b.fraction, 0.25), 2) << " / " << num(quantile(b.fraction, 0.5), 2)
        << " / " << num(quantile(b.fraction, 0.75), 2) << " | "
        << num(1e3 * quantile(b.depth, 0.5), 1) << ", "
        << num(b.depth.empty() ? std::nan("")
                               : 1e3 * *std::max_element(b.depth.begin(), b.depth.end()),
               1)
        << " | " << b.goal_missed << " (" << num(quantile(b.goal_error_m, 0.5), 3) << ") | "
        << b.other << " | "
        << (b.expert_rad.empty()
                ? std::string("–")
                : num(quantile(b.expert_rad, 0.5), 3) + ", " + std::to_string(b.expert_rad.size()))
        << " |\n";
  }
}

}  // namespace fmp::evaluator
