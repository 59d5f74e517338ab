// The trajectory NLP as an Ipopt TNLP that lives for one solve and copies its result out.
#include "fmp/expert/optimizer.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <chrono>
#include <cmath>
#include <type_traits>
#include <map>
#include <mutex>
#include <set>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"

namespace fmp::expert {

const char* optimizeStatusName(OptimizeStatus status) {
  switch (status) {
    case OptimizeStatus::Converged: return "converged";
    case OptimizeStatus::Acceptable: return "acceptable";
    case OptimizeStatus::IterationLimit: return "iteration_limit";
    case OptimizeStatus::TimeLimit: return "time_limit";
    case OptimizeStatus::Infeasible: return "infeasible";
    case OptimizeStatus::Failed: return "failed";
  }
  return "unknown";
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

/// One (waypoint, body) clearance constraint.
/// One clearance constraint: a body at waypoint `waypoint`, or at the midpoint of segment
/// (waypoint, waypoint + 1) when `midpoint` (so segments stay clear, not just their ends).
struct ActivePair {
  int waypoint;  ///< 1 .. K-2 for waypoints, 0 .. K-2 for midpoints
  int body;      ///< link index of the robot body
  bool midpoint{false};
  int other{0};  ///< obstacle index (>= 0), or -1 - other body for a self pair
  int key() const { return 2 * waypoint + (midpoint ? 1 : 0); }
  bool operator<(const ActivePair& o) const {
    if (key() != o.key()) return key() < o.key();
    return body != o.body ? body < o.body : other < o.other;
  }
};

int otherOf(const Proximity& p) { return p.obstacle >= 0 ? p.obstacle : -1 - p.other_link; }

class TrajectoryNlp : public Ipopt::TNLP {
 public:
  TrajectoryNlp(CollisionChecker& world, const JointPath& init, const std::vector<ActivePair>& active,
                const OptimizerSettings& s)
      : world_(world), robot_(world.robot()), settings_(s), dof_(robot_.dof()),
        k_(static_cast<int>(init.size())), init_(init), active_(active), best_(init) {
    // M = D1ᵀD1 + w D2ᵀD2 over all K waypoints (per joint); f = Σ_j q_jᵀ M q_j.
    m_ = Eigen::MatrixXd::Zero(k_, k_);
    for (int t = 0; t + 1 < k_; ++t) {
      m_(t, t) += 1; m_(t + 1, t + 1) += 1; m_(t, t + 1) -= 1; m_(t + 1, t) -= 1;
    }
    const double w = s.acceleration_weight;
    for (int t = 1; t + 1 < k_; ++t) {
      const int idx[3] = {t - 1, t, t + 1};
      const double c[3] = {1, -2, 1};
      for (int a = 0; a < 3; ++a) for (int b = 0; b < 3; ++b) m_(idx[a], idx[b]) += w * c[a] * c[b];
    }
    for (size_t i = 0; i < active_.size(); ++i) by_sample_[active_[i].key()].push_back(static_cast<int>(i));
    for (const ActivePair& p : active_) jac_entries_ += p.midpoint ? dof_ * ((p.waypoint >= 1) + (p.waypoint + 1 <= k_ - 2)) : dof_;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = (k_ - 2) * dof_;
    m = (k_ - 1) * dof_ + static_cast<Index>(active_.size());
    nnz_jac = 2 * (k_ - 3) * dof_ + 2 * dof_ + jac_entries_;
    // Lower triangle of the banded Hessian: per joint, bandwidth 2 over interior waypoints.
    const int interior = k_ - 2;
    nnz_h = dof_ * (interior + std::max(0, interior - 1) + std::max(0, interior - 2));
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = robot_.lowerLimits()[i % dof_];
      x_u[i] = robot_.upperLimits()[i % dof_];
    }
    const Index steps = (k_ - 1) * dof_;
    for (Index c = 0; c < steps; ++c) {
      g_l[c] = -settings_.max_step_rad;
      g_u[c] = settings_.max_step_rad;
    }
    for (Index c = steps; c < m; ++c) {
      g_l[c] = settings_.safety_distance_m;
      g_u[c] = 2e19;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (!init_x) return false;
    for (Index i = 0; i < n; ++i) x[i] = init_[static_cast<size_t>(i / dof_ + 1)][i % dof_];
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& f) override {
    const Eigen::MatrixXd q = full(x);  // K x dof
    f = (q.transpose() * m_ * q).trace();
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    const Eigen::MatrixXd q = full(x);
    const Eigen::MatrixXd g = 2.0 * m_ * q;
    for (Index i = 0; i < n; ++i) grad[i] = g(i / dof_ + 1, i % dof_);
    return true;
  }

  bool eval_g(Index, const Number* x, bool new_x, Index, Number* g) override {
    const Eigen::MatrixXd q = full(x);
    Index c = 0;
    for (int t = 0; t + 1 < k_; ++t) {
      for (int j = 0; j < dof_; ++j) g[c++] = q(t + 1, j) - q(t, j);
    }
    if (new_x || !evaluated_) evaluate(x);
    for (size_t i = 0; i < active_.size(); ++i) g[c++] = values_[i];
    rememberIfFeasible(x, g, c);
    return true;
  }

  /// Ipopt stops at the first iteration past this (its own max_cpu_time counts every thread of
  /// the process).
  void setDeadline(std::chrono::steady_clock::time_point deadline) { deadline_ = deadline; }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number, Number, Number, Number, Number,
                             Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    return std::chrono::steady_clock::now() < deadline_;
  }

  bool eval_jac_g(Index, const Number* x, bool new_x, Index, Index, Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      Index e = 0, c = 0;
      for (int t = 0; t + 1 < k_; ++t) {
        for (int j = 0; j < dof_; ++j, ++c) {
          if (t >= 1) { rows[e] = c; cols[e] = var(t, j); ++e; }
          if (t + 1 <= k_ - 2) { rows[e] = c; cols[e] = var(t + 1, j); ++e; }
        }
      }
      for (const ActivePair& p : active_) {
        for (int t : touched(p)) {
          for (int j = 0; j < dof_; ++j) { rows[e] = c; cols[e] = var(t, j); ++e; }
        }
        ++c;
      }
      return true;
    }
    if (new_x || !evaluated_) evaluate(x);
    Index e = 0;
    for (int t = 0; t + 1 < k_; ++t) {
      for (int j = 0; j < dof_; ++j) {
        if (t >= 1) values[e++] = -1.0;
        if (t + 1 <= k_ - 2) values[e++] = 1.0;
      }
    }
    for (size_t i = 0; i < active_.size(); ++i) {
      const double share = active_[i].midpoint ? 0.5 : 1.0;  // d/dq_t of q at the midpoint
      for (size_t n = 0; n < touched(active_[i]).size(); ++n) {
        for (int j = 0; j < dof_; ++j) values[e++] = share * gradients_[i][j];
      }
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    Index e = 0;
    for (int j = 0; j < dof_; ++j) {
      for (int t = 1; t <= k_ - 2; ++t) {
        for (int u = std::max(1, t - 2); u <= t; ++u) {
          if (values == nullptr) {
            rows[e] = var(t, j);
            cols[e] = var(u, j);
          } else {
            values[e] = obj_factor * 2.0 * m_(t, u);
          }
          ++e;
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number obj, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    const bool converged = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    best_ = init_;
    if (!converged && !best_feasible_x_.empty()) {
      // Cut short: the best feasible point Ipopt evaluated beats its last iterate.
      for (Index i = 0; i < n; ++i) best_[static_cast<size_t>(i / dof_ + 1)][i % dof_] = best_feasible_x_[static_cast<size_t>(i)];
      objective_ = best_feasible_f_;
      returned_best_feasible_ = true;
      return;
    }
    for (Index i = 0; i < n; ++i) best_[static_cast<size_t>(i / dof_ + 1)][i % dof_] = x[i];
    objective_ = obj;
  }

  const JointPath& result() const { return best_; }
  double objective() const { return objective_; }
  bool returnedBestFeasible() const { return returned_best_feasible_; }

 private:
  Index var(int waypoint, int joint) const { return (waypoint - 1) * dof_ + joint; }

  /// Free waypoints a constraint depends on.
  std::vector<int> touched(const ActivePair& p) const {
    if (!p.midpoint) return {p.waypoint};
    std::vector<int> t;
    if (p.waypoint >= 1) t.push_back(p.waypoint);
    if (p.waypoint + 1 <= k_ - 2) t.push_back(p.waypoint + 1);
    return t;
  }

  /// Keeps x when every constraint holds (to 1e-6) and its objective is the best so far.
  void rememberIfFeasible(const Number* x, const Number* g, Index m) {
    const Index steps = (k_ - 1) * dof_;
    for (Index c = 0; c < steps; ++c) {
      if (std::abs(g[c]) > settings_.max_step_rad + 1e-6) return;
    }
    for (Index c = steps; c < m; ++c) {
      if (g[c] < settings_.safety_distance_m - 1e-6) return;
    }
    const Eigen::MatrixXd q = full(x);
    const double f = (q.transpose() * m_ * q).trace();
    if (!best_feasible_x_.empty() && f >= best_feasible_f_) return;
    best_feasible_f_ = f;
    best_feasible_x_.assign(x, x + (k_ - 2) * dof_);
  }

  Eigen::MatrixXd full(const Number* x) const {
    Eigen::MatrixXd q(k_, dof_);
    q.row(0) = init_.front().transpose();
    q.row(k_ - 1) = init_.back().transpose();
    for (int t = 1; t <= k_ - 2; ++t) {
      for (int j = 0; j < dof_; ++j) q(t, j) = x[var(t, j)];
    }
    return q;
  }

  /// Signed distances and gradients of the active pairs at x (one proximity query per waypoint).
  void evaluate(const Number* x) {
    const double cap = 2.0 * settings_.active_distance_m + settings_.safety_distance_m;
    values_.assign(active_.size(), cap);
    gradients_.assign(active_.size(), Eigen::VectorXd::Zero(dof_));
    const Eigen::MatrixXd qs = full(x);
    for (const auto& [key, indices] : by_sample_) {
      const int t = key / 2;
      Eigen::VectorXd q = qs.row(t).transpose();
      if (key % 2 == 1) q = 0.5 * (q + qs.row(t + 1).transpose());
      q = q.cwiseMax(robot_.lowerLimits()).cwiseMin(robot_.upperLimits());
      const std::vector<Proximity> near = world_.nearPairs(q, cap, true);
      const KinematicsData& kin = world_.kinematics();
      for (int i : indices) {
        const ActivePair& p = active_[static_cast<size_t>(i)];
        for (const Proximity& pr : near) {
          if (pr.link != p.body || otherOf(pr) != p.other || pr.distance_m >= values_[static_cast<size_t>(i)]) continue;
          values_[static_cast<size_t>(i)] = pr.distance_m;
          Eigen::VectorXd grad = pointJacobianBase(robot_, kin, pr.link, pr.point_on_link_base).transpose() * pr.normal_base;
          if (pr.other_link >= 0) {
            // The other body moves too: d grows when it moves against the normal.
            grad -= pointJacobianBase(robot_, kin, pr.other_link, pr.point_on_other_base).transpose() * pr.normal_base;
          }
          gradients_[static_cast<size_t>(i)] = grad;
        }
      }
    }
    evaluated_ = true;
  }

  CollisionChecker& world_;
  const RobotModel& robot_;
  OptimizerSettings settings_;
  int dof_;
  int k_;
  JointPath init_;
  std::vector<ActivePair> active_;
  std::map<int, std::vector<int>> by_sample_;  ///< constraint indices by sample key
  Index jac_entries_{0};
  Eigen::MatrixXd m_;
  std::vector<double> values_;
  std::vector<Eigen::VectorXd> gradients_;
  bool evaluated_{false};
  JointPath best_;
  double objective_{0.0};
  std::chrono::steady_clock::time_point deadline_{std::chrono::steady_clock::time_point::max()};
  std::vector<double> best_feasible_x_;
  double best_feasible_f_{0.0};
  bool returned_best_feasible_{false};
};

/// Sets an Ipopt option and refuses one Ipopt does not take (a typo or a value out of range
/// would otherwise be ignored with a line on stdout).
template <class T>
void setOption(Ipopt::IpoptApplication& app, const std::string& name, const T& value) {
  bool ok;
  if constexpr (std::is_same_v<T, std::string> || std::is_same_v<T, const char*>) {
    ok = app.Options()->SetStringValue(name, value);
  } else if constexpr (std::is_integral_v<T>) {
    ok = app.Options()->SetIntegerValue(name, static_cast<Ipopt::Index>(value));
  } else {
    ok = app.Options()->SetNumericValue(name, value);
  }
  if (!ok) throw Error("optimizer: Ipopt refused option '" + name + "'");
}

/// (waypoint, body) pairs nearer than `distance` along the path, added to `active`.
int addNearPairs(CollisionChecker& world, const JointPath& path, double distance, std::set<ActivePair>& active) {
  int added = 0;
  const int k = static_cast<int>(path.size());
  for (int t = 0; t + 1 < k; ++t) {
    if (t >= 1) {
      for (const Proximity& p : world.nearPairs(path[static_cast<size_t>(t)], distance, true)) {
        if (active.insert({t, p.link, false, otherOf(p)}).second) ++added;
      }
    }
    const Eigen::VectorXd mid = 0.5 * (path[static_cast<size_t>(t)] + path[static_cast<size_t>(t) + 1]);
    for (const Proximity& p : world.nearPairs(mid, distance, true)) {
      if (active.insert({t, p.link, true, otherOf(p)}).second) ++added;
    }
  }
  return added;
}

}  // namespace

JointPath resampleKeepingVertices(const JointPath& path, int count) {
  if (count < 2) throw Error("optimizer: need at least 2 waypoints, got " + std::to_string(count));
  const size_t segments = path.size() < 2 ? 0 : path.size() - 1;
  if (segments == 0 || static_cast<int>(segments) > count - 1) return resampleUniform(path, count);
  // Steps per segment: one each, the rest by length (largest remainder; ties to the earlier
  // segment), so the vertices — corners the shortcutter validated — stay waypoints.
  std::vector<double> length(segments);
  double total = 0;
  for (size_t i = 0; i < segments; ++i) total += length[i] = (path[i + 1] - path[i]).norm();
  const int spare = count - 1 - static_cast<int>(segments);
  std::vector<int> steps(segments, 1);
  std::vector<std::pair<double, size_t>> remainder;
  int given = 0;
  for (size_t i = 0; i < segments; ++i) {
    const double share = total > 0 ? spare * length[i] / total : static_cast<double>(spare) / static_cast<double>(segments);
    const int whole = static_cast<int>(std::floor(share));
    steps[i] += whole;
    given += whole;
    remainder.emplace_back(-(share - whole), i);
  }
  std::sort(remainder.begin(), remainder.end());
  for (int k = 0; k < spare - given; ++k) ++steps[remainder[static_cast<size_t>(k)].second];
  JointPath out{path.front()};
  for (size_t i = 0; i < segments; ++i) {
    for (int k = 1; k <= steps[i]; ++k) {
      out.push_back(k == steps[i] ? path[i + 1] : Eigen::VectorXd(path[i] + (path[i + 1] - path[i]) * (static_cast<double>(k) / steps[i])));
    }
  }
  return out;
}

namespace {

OptimizeStatus mapStatus(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return OptimizeStatus::Converged;
    case Ipopt::Solved_To_Acceptable_Level: return OptimizeStatus::Acceptable;
    case Ipopt::Maximum_Iterations_Exceeded: return OptimizeStatus::IterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded: return OptimizeStatus::TimeLimit;
    case Ipopt::User_Requested_Stop: return OptimizeStatus::TimeLimit;  // the wall-clock deadline
    case Ipopt::Infeasible_Problem_Detected: return OptimizeStatus::Infeasible;
    default: return OptimizeStatus::Failed;
  }
}

std::string statusText(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "Ipopt_Status_" + std::to_string(static_cast<int>(s));
  }
}

}  // namespace

OptimizeResult optimizeTrajectory(CollisionChecker& world, const JointPath& initial, const OptimizerSettings& settings) {
  if (settings.waypoints < 3) throw Error("optimizer: waypoints must be >= 3, got " + std::to_string(settings.waypoints));
  if (initial.size() < 2) throw Error("optimizer: the initial path needs a start and a goal");
  const auto t0 = std::chrono::steady_clock::now();
  OptimizeResult out;
  JointPath path = resampleKeepingVertices(initial, settings.waypoints);
  std::set<ActivePair> active;
  addNearPairs(world, path, settings.active_distance_m, active);

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::IpoptApplication& a = *app;
  setOption(a, "sb", std::string("yes"));
  setOption(a, "print_level", 0);
  setOption(a, "hessian_approximation", std::string("exact"));
  setOption(a, "mu_strategy", std::string("adaptive"));
  setOption(a, "tol", settings.tolerance);
  setOption(a, "acceptable_tol", 1e-2);
  setOption(a, "acceptable_iter", 5);
  // Both violations are held to what the verification accepts (1e-4 on the step bound).
  setOption(a, "constr_viol_tol", 1e-4);
  setOption(a, "acceptable_constr_viol_tol", 1e-4);
  setOption(a, "max_iter", settings.max_iterations);
  setOption(a, "linear_solver", std::string("mumps"));
  // MUMPS' default workspace (+1000 %) costs more in allocation and page faults than the
  // factorisation of these small banded systems.
  setOption(a, "mumps_mem_percent", 100);
  // No warm start: get_starting_point gives x only, so Ipopt would read multipliers nobody set.
  setOption(a, "warm_start_init_point", std::string("no"));
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw Error("optimizer: Ipopt failed to initialise");
  // max_cpu_s is the wall-clock time inside Ipopt, all rounds together, enforced through the
  // NLP's intermediate callback; waiting for another worker's solve does not count.
  double solve_s = 0;

  for (int round = 0; round < settings.active_set_rounds; ++round) {
    Ipopt::SmartPtr<TrajectoryNlp> nlp =
        new TrajectoryNlp(world, path, std::vector<ActivePair>(active.begin(), active.end()), settings);
    Ipopt::ApplicationReturnStatus status;
    {
      // Debian's sequential MUMPS keeps Fortran module state: concurrent factorisations crash,
      // so solves are serialised across worker threads (planning and checks still overlap).
      static std::mutex mumps_mutex;
      std::lock_guard<std::mutex> lock(mumps_mutex);
      const auto begin = std::chrono::steady_clock::now();
      nlp->setDeadline(begin + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(std::max(0.0, settings.max_cpu_s - solve_s))));
      status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(nlp));
      solve_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    }
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    if (Ipopt::IsValid(stats)) out.iterations += stats->IterationCount();
    ++out.rounds;
    out.status = mapStatus(status);
    out.ipopt_status = statusText(status);
    out.collision_constraints = static_cast<int>(active.size());
    path = nlp->result();
    out.objective = nlp->objective();
    out.best_feasible = nlp->returnedBestFeasible();
    if (out.status != OptimizeStatus::Converged && out.status != OptimizeStatus::Acceptable) break;
    if (solve_s > settings.max_cpu_s) break;
    // Pairs that became near during the solve get constraints; stop when nothing new is near.
    if (addNearPairs(world, path, settings.safety_distance_m + 0.25 * settings.active_distance_m, active) == 0) break;
  }
  out.path = path;
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace fmp::expert
