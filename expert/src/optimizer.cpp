// The trajectory NLP as an Ipopt TNLP that lives for one solve and copies its result out.
#include "fmp/expert/optimizer.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <mutex>
#include <type_traits>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/sphere_checker.h"

namespace fmp::expert {

const char* optimizeStatusName(OptimizeStatus status) {
  switch (status) {
    case OptimizeStatus::Converged:
      return "converged";
    case OptimizeStatus::Acceptable:
      return "acceptable";
    case OptimizeStatus::IterationLimit:
      return "iteration_limit";
    case OptimizeStatus::TimeLimit:
      return "time_limit";
    case OptimizeStatus::Stalled:
      return "stalled";
    case OptimizeStatus::Infeasible:
      return "infeasible";
    case OptimizeStatus::Failed:
      return "failed";
  }
  return "unknown";
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

/// The swept clearance rows: one per (segment, moving body), the body's distance to the scene
/// and to other bodies over the segment's sub-samples at the check resolution (its ends
/// included), re-evaluated at every iterate, so nothing is frozen and no pair becomes near
/// unseen. A row aggregates its (sub-sample, pair) distances d_k with a soft minimum,
/// −τ log Σ exp(−d_k/τ), which is never above the least d_k and at most τ·ln(terms) below it:
/// a plain minimum's gradient jumps whenever another sub-sample or pair becomes the nearest,
/// and Ipopt then oscillates instead of converging. Each d_k's gradient is the witness normal
/// times the point Jacobians, shared between the segment's two waypoints by the sub-sample's
/// interpolation weight. Beyond `cap` a row is inactive: value cap, gradient 0.
class ClearanceRows {
 public:
  /// `checker` flags the sub-samples within the cap (batched) and gives their witnesses.
  ClearanceRows(CollisionChecker& checker, int waypoints, int substeps, double cap,
                double softmin_m)
      : checker_(checker),
        robot_(checker.robot()),
        k_(waypoints),
        n_(substeps),
        cap_(cap),
        tau_(softmin_m) {
    slot_.assign(robot_.links().size(), -1);
    for (int body : robot_.bodies()) {
      if (robot_.ancestorJoints(body).empty()) continue;  // fixed to the base: no row can move it
      slot_[static_cast<size_t>(body)] = static_cast<int>(bodies_.size());
      bodies_.push_back(body);
    }
  }

  int rows() const { return (k_ - 1) * static_cast<int>(bodies_.size()); }
  int row(int segment, int slot) const { return segment * static_cast<int>(bodies_.size()) + slot; }
  int segmentOf(int row) const { return row / static_cast<int>(bodies_.size()); }
  const std::vector<double>& values() const { return value_; }
  /// d row / d q_s and d row / d q_{s+1} for the row's segment s (dof each).
  const Eigen::VectorXd& gradientStart(int row) const { return grad_a_[static_cast<size_t>(row)]; }
  const Eigen::VectorXd& gradientEnd(int row) const { return grad_b_[static_cast<size_t>(row)]; }
  int64_t configurations() const { return configurations_; }

  /// Evaluates every row at the waypoints `q` (K x dof).
  void evaluate(const Eigen::MatrixXd& q) {
    const int dof = robot_.dof();
    const int samples = (k_ - 1) * n_ + 1;
    columns_.resize(static_cast<size_t>(samples));
    for (int s = 0; s + 1 < k_; ++s) {
      const Eigen::VectorXd a = q.row(s).transpose(), b = q.row(s + 1).transpose();
      for (int i = 0; i < n_; ++i)
        columns_[static_cast<size_t>(s * n_ + i)] = i == 0 ? a : segmentPoint(a, b, i, n_);
    }
    columns_.back() = q.row(k_ - 1).transpose();
    for (Eigen::VectorXd& c : columns_)
      c = c.cwiseMax(robot_.lowerLimits()).cwiseMin(robot_.upperLimits());
    // Screen: only sub-samples within the cap of the scene (or in self collision) need witnesses;
    // waypoints and segment midpoints always get them (self proximity is not screened).
    BatchOptions screen;
    screen.clearance_m = cap_;
    screen.stop_at_first = false;
    const BatchResult near = checker_.checkBatch(columns_, screen);
    terms_.resize(static_cast<size_t>(rows()));
    for (std::vector<Term>& t : terms_) t.clear();
    gradients_.clear();
    for (int c = 0; c < samples; ++c) {
      const int s = std::min(c / n_, k_ - 2), i = c - s * n_;  // segment s, sub-sample i of n_
      const bool always = i == 0 || i == n_ || 2 * i == n_;
      if (!always && !near.flagged[static_cast<size_t>(c)]) continue;
      ++configurations_;
      const std::vector<Proximity> pairs =
          checker_.nearPairs(columns_[static_cast<size_t>(c)], cap_, true);
      if (pairs.empty()) continue;
      const KinematicsData& kin = checker_.kinematics();
      for (const Proximity& p : pairs) {
        const int slot = p.link >= 0 ? slot_[static_cast<size_t>(p.link)] : -1;
        const int other_slot = p.other_link >= 0 ? slot_[static_cast<size_t>(p.other_link)] : -1;
        if (slot < 0 && other_slot < 0) continue;
        Eigen::VectorXd g =
            pointJacobianBase(robot_, kin, p.link, p.point_on_link_base).transpose() *
            p.normal_base;
        if (p.other_link >= 0) {
          // The other body moves too: d grows when it moves against the normal.
          g -= pointJacobianBase(robot_, kin, p.other_link, p.point_on_other_base).transpose() *
               p.normal_base;
        }
        const size_t offset = gradients_.size();
        gradients_.insert(gradients_.end(), g.data(), g.data() + dof);
        const double u = static_cast<double>(i) / n_;
        // The sub-sample belongs to segment s and, at a shared end, to segment s − 1 too.
        for (int sl : {slot, other_slot}) {
          if (sl < 0) continue;
          terms_[static_cast<size_t>(row(s, sl))].push_back({p.distance_m, u, offset});
          if (i == 0 && s > 0)
            terms_[static_cast<size_t>(row(s - 1, sl))].push_back({p.distance_m, 1.0, offset});
        }
      }
    }
    value_.assign(static_cast<size_t>(rows()), cap_);
    grad_a_.resize(static_cast<size_t>(rows()));
    grad_b_.resize(static_cast<size_t>(rows()));
    for (size_t r = 0; r < terms_.size(); ++r) {
      grad_a_[r].setZero(dof);
      grad_b_[r].setZero(dof);
      const std::vector<Term>& t = terms_[r];
      if (t.empty()) continue;
      double least = t.front().d;
      for (const Term& x : t) least = std::min(least, x.d);
      double sum = 0;
      for (const Term& x : t) sum += std::exp(-(x.d - least) / tau_);
      value_[r] = std::min(cap_, least - tau_ * std::log(sum));
      for (const Term& x : t) {
        const double w = std::exp(-(x.d - least) / tau_) / sum;
        const Eigen::Map<const Eigen::VectorXd> g(gradients_.data() + x.g, dof);
        grad_a_[r] += (w * (1.0 - x.u)) * g;
        grad_b_[r] += (w * x.u) * g;
      }
    }
  }

 private:
  struct Term {
    double d;  ///< distance of one pair at one sub-sample
    double u;  ///< the sub-sample's position on the segment (0 = start, 1 = end)
    size_t g;  ///< offset of d d / d q (dof values) in gradients_
  };
  CollisionChecker& checker_;
  const RobotModel& robot_;
  int k_, n_;
  double cap_, tau_;
  std::vector<int> slot_;    ///< row slot per link, -1 for links without a row
  std::vector<int> bodies_;  ///< link per slot
  // Buffers kept across evaluations.
  std::vector<Eigen::VectorXd> columns_;
  std::vector<std::vector<Term>> terms_;
  std::vector<double> gradients_;
  std::vector<double> value_;
  std::vector<Eigen::VectorXd> grad_a_, grad_b_;
  int64_t configurations_{0};
};

class TrajectoryNlp : public Ipopt::TNLP {
 public:
  /// Clearance rows are given to Ipopt times this, so its 1e-4 violation tolerance (the step
  /// bound's, matched to the verifier) is 1 mm of clearance: the verifier needs no contact, and
  /// a row held to the micrometre makes Ipopt chase the soft minimum's last wiggles.
  static constexpr double kRowScale = 0.1;

  /// `lower` holds each clearance row's bound: d_safe, or the initial guess's value where that is
  /// already below (the checker's model may be more pessimistic than the judge that passed the
  /// seed; such a row may not get worse).
  TrajectoryNlp(ClearanceRows& rows, const RobotModel& robot, const JointPath& init,
                std::vector<double> lower, const OptimizerSettings& s)
      : rows_(rows),
        robot_(robot),
        settings_(s),
        dof_(robot_.dof()),
        k_(static_cast<int>(init.size())),
        init_(init),
        lower_(std::move(lower)),
        best_(init) {
    // M = D1ᵀD1 + w D2ᵀD2 over all K waypoints (per joint); f = Σ_j q_jᵀ M q_j.
    m_ = Eigen::MatrixXd::Zero(k_, k_);
    for (int t = 0; t + 1 < k_; ++t) {
      m_(t, t) += 1;
      m_(t + 1, t + 1) += 1;
      m_(t, t + 1) -= 1;
      m_(t + 1, t) -= 1;
    }
    const double w = s.acceleration_weight;
    for (int t = 1; t + 1 < k_; ++t) {
      const int idx[3] = {t - 1, t, t + 1};
      const double c[3] = {1, -2, 1};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m_(idx[a], idx[b]) += w * c[a] * c[b];
    }
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = (k_ - 2) * dof_;
    m = (k_ - 1) * dof_ + rows_.rows();
    // Step rows touch 1–2 free waypoints; a clearance row touches its segment's free ends.
    nnz_jac = 2 * (k_ - 3) * dof_ + 2 * dof_;
    for (int r = 0; r < rows_.rows(); ++r)
      nnz_jac += dof_ * static_cast<Index>(freeEnds(rows_.segmentOf(r)).size());
    // Lower triangle of the banded Hessian: per joint, bandwidth 2 over interior waypoints.
    const int interior = k_ - 2;
    nnz_h = dof_ * (interior + std::max(0, interior - 1) + std::max(0, interior - 2));
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    // Joint limits, within a corridor around the initial guess: a linearised clearance row
    // cannot see an obstacle it would cross in one long step, so the iterate stays in the seed's
    // neighbourhood (the seed is collision-free; the optimiser smooths and shortens it there).
    const double corridor = settings_.corridor_rad > 0 ? settings_.corridor_rad : 1e19;
    for (Index i = 0; i < n; ++i) {
      const double q0 = init_[static_cast<size_t>(i / dof_ + 1)][i % dof_];
      x_l[i] = std::max(robot_.lowerLimits()[i % dof_], q0 - corridor);
      x_u[i] = std::min(robot_.upperLimits()[i % dof_], q0 + corridor);
    }
    const Index steps = (k_ - 1) * dof_;
    for (Index c = 0; c < steps; ++c) {
      g_l[c] = -settings_.max_step_rad;
      g_u[c] = settings_.max_step_rad;
    }
    for (Index c = steps; c < m; ++c) {
      g_l[c] = kRowScale * lower_[static_cast<size_t>(c - steps)];
      g_u[c] = 2e19;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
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

  bool eval_g(Index, const Number* x, bool new_x, Index m, Number* g) override {
    const Eigen::MatrixXd q = full(x);
    Index c = 0;
    for (int t = 0; t + 1 < k_; ++t) {
      for (int j = 0; j < dof_; ++j) g[c++] = q(t + 1, j) - q(t, j);
    }
    if (new_x || !evaluated_) evaluate(q);
    for (double v : rows_.values()) g[c++] = kRowScale * v;
    rememberIfFeasible(x, g, m);
    return true;
  }

  /// Ipopt stops at the first iteration past this (its own max_cpu_time counts every thread of
  /// the process).
  void setDeadline(std::chrono::steady_clock::time_point deadline) { deadline_ = deadline; }

  /// Stops Ipopt past the deadline, or when it stalls (OptimizerSettings::stall_window): a
  /// feasible point better than the initial guess is held, and its objective is within
  /// stall_gap of the least objective of the last stall_window iterates, feasible or not.
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index, Number objective, Number, Number,
                             Number, Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    if (std::chrono::steady_clock::now() >= deadline_) return false;
    if (mode != Ipopt::RegularMode || settings_.stall_window <= 0) return true;
    recent_.push_back(objective);
    if (static_cast<int>(recent_.size()) > settings_.stall_window) recent_.pop_front();
    if (!improved_ || static_cast<int>(recent_.size()) < settings_.stall_window) return true;
    const double least = *std::min_element(recent_.begin(), recent_.end());
    stalled_ = best_feasible_f_ <= least + settings_.stall_gap * std::abs(least);
    return !stalled_;
  }
  bool stalled() const { return stalled_; }

  bool eval_jac_g(Index, const Number* x, bool new_x, Index, Index, Index* rows, Index* cols,
                  Number* values) override {
    if (values == nullptr) {
      Index e = 0, c = 0;
      for (int t = 0; t + 1 < k_; ++t) {
        for (int j = 0; j < dof_; ++j, ++c) {
          if (t >= 1) {
            rows[e] = c;
            cols[e] = var(t, j);
            ++e;
          }
          if (t + 1 <= k_ - 2) {
            rows[e] = c;
            cols[e] = var(t + 1, j);
            ++e;
          }
        }
      }
      for (int r = 0; r < rows_.rows(); ++r, ++c) {
        for (int t : freeEnds(rows_.segmentOf(r))) {
          for (int j = 0; j < dof_; ++j) {
            rows[e] = c;
            cols[e] = var(t, j);
            ++e;
          }
        }
      }
      return true;
    }
    if (new_x || !evaluated_) evaluate(full(x));
    Index e = 0;
    for (int t = 0; t + 1 < k_; ++t) {
      for (int j = 0; j < dof_; ++j) {
        if (t >= 1) values[e++] = -1.0;
        if (t + 1 <= k_ - 2) values[e++] = 1.0;
      }
    }
    for (int r = 0; r < rows_.rows(); ++r) {
      const int s = rows_.segmentOf(r);
      for (int t : freeEnds(s)) {
        const Eigen::VectorXd& g = t == s ? rows_.gradientStart(r) : rows_.gradientEnd(r);
        for (int j = 0; j < dof_; ++j) values[e++] = kRowScale * g[j];
      }
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* rows, Index* cols, Number* values) override {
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

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    const bool converged = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    best_ = init_;
    if (!converged && !best_feasible_x_.empty()) {
      // Cut short: the best feasible point Ipopt evaluated beats its last iterate.
      for (Index i = 0; i < n; ++i)
        best_[static_cast<size_t>(i / dof_ + 1)][i % dof_] =
            best_feasible_x_[static_cast<size_t>(i)];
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
  int evaluations() const { return evaluations_; }

 private:
  Index var(int waypoint, int joint) const { return (waypoint - 1) * dof_ + joint; }

  /// The free waypoints (1 .. K-2) of segment s: s and s + 1 where not fixed.
  std::vector<int> freeEnds(int s) const {
    std::vector<int> t;
    if (s >= 1) t.push_back(s);
    if (s + 1 <= k_ - 2) t.push_back(s + 1);
    return t;
  }

  /// Keeps x when every constraint holds (to 1e-6) and its objective is the best so far.
  void rememberIfFeasible(const Number* x, const Number* g, Index m) {
    const Index steps = (k_ - 1) * dof_;
    for (Index c = 0; c < steps; ++c) {
      if (std::abs(g[c]) > settings_.max_step_rad + 1e-6) return;
    }
    for (Index c = steps; c < m; ++c) {
      if (g[c] < kRowScale * lower_[static_cast<size_t>(c - steps)] - 1e-7) return;
    }
    const Eigen::MatrixXd q = full(x);
    const double f = (q.transpose() * m_ * q).trace();
    if (!best_feasible_x_.empty() && f >= best_feasible_f_) return;
    if (!best_feasible_x_.empty()) improved_ = true;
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

  void evaluate(const Eigen::MatrixXd& q) {
    rows_.evaluate(q);
    ++evaluations_;
    evaluated_ = true;
  }

  ClearanceRows& rows_;
  const RobotModel& robot_;
  OptimizerSettings settings_;
  int dof_;
  int k_;
  JointPath init_;
  std::vector<double> lower_;
  Eigen::MatrixXd m_;
  bool evaluated_{false};
  int evaluations_{0};
  JointPath best_;
  double objective_{0.0};
  std::chrono::steady_clock::time_point deadline_{std::chrono::steady_clock::time_point::max()};
  std::vector<double> best_feasible_x_;
  double best_feasible_f_{0.0};
  bool returned_best_feasible_{false};
  std::deque<double> recent_;  ///< objectives of the last stall_window iterates
  bool improved_{false};       ///< a feasible point better than the initial guess was evaluated
  bool stalled_{false};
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

}  // namespace

JointPath resampleKeepingVertices(const JointPath& path, int count) {
  if (count < 2) throw Error("optimizer: need at least 2 waypoints, got " + std::to_string(count));
  const size_t segments = path.size() < 2 ? 0 : path.size() - 1;
  if (segments == 0 || static_cast<int>(segments) > count - 1) return resampleUniform(path, count);
  // Steps per segment: one each, the rest by length (largest remainder; ties to the earlier
  // segment), so the vertices — corners the shortcutter validated — stay waypoints.
  std::vector<double> length(segments);
  double total = 0;
  // Length is the largest joint's travel, the measure of the per-step bound.
  for (size_t i = 0; i < segments; ++i)
    total += length[i] = (path[i + 1] - path[i]).cwiseAbs().maxCoeff();
  const int spare = count - 1 - static_cast<int>(segments);
  std::vector<int> steps(segments, 1);
  std::vector<std::pair<double, size_t>> remainder;
  int given = 0;
  for (size_t i = 0; i < segments; ++i) {
    const double share = total > 0 ? spare * length[i] / total
                                   : static_cast<double>(spare) / static_cast<double>(segments);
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
      out.push_back(k == steps[i]
                        ? path[i + 1]
                        : Eigen::VectorXd(path[i] + (path[i + 1] - path[i]) *
                                                        (static_cast<double>(k) / steps[i])));
    }
  }
  return out;
}

namespace {

OptimizeStatus mapStatus(Ipopt::ApplicationReturnStatus s, bool stalled) {
  if (stalled) return OptimizeStatus::Stalled;
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return OptimizeStatus::Converged;
    case Ipopt::Solved_To_Acceptable_Level:
      return OptimizeStatus::Acceptable;
    case Ipopt::Maximum_Iterations_Exceeded:
      return OptimizeStatus::IterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return OptimizeStatus::TimeLimit;
    case Ipopt::User_Requested_Stop:
      return OptimizeStatus::TimeLimit;  // the wall-clock deadline
    case Ipopt::Infeasible_Problem_Detected:
      return OptimizeStatus::Infeasible;
    default:
      return OptimizeStatus::Failed;
  }
}

std::string statusText(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    default:
      return "Ipopt_Status_" + std::to_string(static_cast<int>(s));
  }
}

}  // namespace

int waypointCount(const JointPath& path, const OptimizerSettings& settings) {
  if (settings.waypoint_spacing_rad <= 0) return settings.waypoints;
  // The largest joint's travel, vertex to vertex, at the given spacing (K − 1 steps).
  double travel = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i)
    travel += (path[i + 1] - path[i]).cwiseAbs().maxCoeff();
  const int k = static_cast<int>(std::ceil(travel / settings.waypoint_spacing_rad - 1e-9)) + 1;
  return std::clamp(k, std::min(settings.min_waypoints, settings.waypoints), settings.waypoints);
}

int stepBoundCount(const JointPath& path, double max_step_rad, int waypoints) {
  if (path.size() < 2 || !(max_step_rad > 0)) return 2;
  double travel = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i)
    travel += (path[i + 1] - path[i]).cwiseAbs().maxCoeff();
  // Bounded for untrusted input: a seed this long is refused by the step check instead.
  const int limit = std::max(2, 16 * waypoints);
  const double steps = std::ceil(travel / max_step_rad - 1e-9);
  if (!(steps + 1 < limit)) return limit;
  int k = std::max(2, static_cast<int>(steps) + 1);
  // The vertex-keeping resampling shares steps by length with whole steps per segment, so a
  // segment may get a step above travel / (K − 1): add steps until none exceeds the bound.
  while (k < limit && maxStep(resampleKeepingVertices(path, k)) > max_step_rad) ++k;
  return std::min(k, limit);
}

OptimizeResult optimizeTrajectory(CollisionChecker& world, const JointPath& initial,
                                  const OptimizerSettings& settings) {
  if (settings.waypoints < 3)
    throw Error("optimizer: waypoints must be >= 3, got " + std::to_string(settings.waypoints));
  if (settings.min_waypoints < 3)
    throw Error("optimizer: min_waypoints must be >= 3, got " +
                std::to_string(settings.min_waypoints));
  if (settings.check_resolution_rad <= 0) {
    throw Error("optimizer: check_resolution_rad must be > 0, got " +
                std::to_string(settings.check_resolution_rad));
  }
  if (settings.acceptable_iterations < 1) {
    throw Error("optimizer: acceptable_iterations must be >= 1, got " +
                std::to_string(settings.acceptable_iterations));
  }
  if (settings.stall_window < 0)
    throw Error("optimizer: stall_window must be >= 0, got " +
                std::to_string(settings.stall_window));
  if (!(settings.stall_gap >= 0))
    throw Error("optimizer: stall_gap must be >= 0, got " + std::to_string(settings.stall_gap));
  if (settings.softmin_m <= 0)
    throw Error("optimizer: softmin_m must be > 0, got " + std::to_string(settings.softmin_m));
  if (initial.size() < 2) throw Error("optimizer: the initial path needs a start and a goal");
  const auto t0 = std::chrono::steady_clock::now();
  OptimizeResult out;
  const JointPath path = resampleKeepingVertices(initial, waypointCount(initial, settings));
  out.waypoints = static_cast<int>(path.size());
  // With the screened checker, rows come from the sphere model: the batched kernel screens the
  // sub-samples and the analytic distances (lower bounds of Bullet's, so a row that holds keeps
  // the exact geometry clear too) have smooth witnesses. Bullet's GJK witnesses jump between
  // features and Ipopt then oscillates (measured: 100 iterations without convergence on the
  // wall test, against 14 with the sphere rows).
  CollisionChecker* rows_checker = &world;
  if (auto* screened = dynamic_cast<ScreenedChecker*>(&world);
      screened && screened->spheresCoverScene()) {
    rows_checker = &screened->spheres();
  }
  const int substeps = std::max(
      1, static_cast<int>(std::ceil(settings.max_step_rad / settings.check_resolution_rad - 1e-9)));
  const double cap = settings.safety_distance_m + settings.active_distance_m;
  ClearanceRows rows(*rows_checker, out.waypoints, substeps, cap, settings.softmin_m);
  out.clearance_rows = rows.rows();

  // The initial guess, checked before optimising: its rows set the bounds where the model is
  // below d_safe already (see TrajectoryNlp).
  {
    Eigen::MatrixXd q(out.waypoints, world.robot().dof());
    for (int t = 0; t < out.waypoints; ++t) q.row(t) = path[static_cast<size_t>(t)].transpose();
    rows.evaluate(q);
  }
  std::vector<double> lower(rows.values().size());
  out.initial_min_clearance_m = cap;
  for (size_t r = 0; r < lower.size(); ++r) {
    lower[r] = settings.keep_initial_clearance
                   ? std::min(settings.safety_distance_m, rows.values()[r])
                   : settings.safety_distance_m;
    out.initial_min_clearance_m = std::min(out.initial_min_clearance_m, rows.values()[r]);
    if (rows.values()[r] < settings.safety_distance_m) ++out.initial_violations;
  }

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::IpoptApplication& a = *app;
  setOption(a, "sb", std::string("yes"));
  setOption(a, "print_level", 0);
  setOption(a, "hessian_approximation", std::string("exact"));
  setOption(a, "mu_strategy", std::string("adaptive"));
  setOption(a, "tol", settings.tolerance);
  setOption(a, "acceptable_tol", 1e-2);
  setOption(a, "acceptable_iter", settings.acceptable_iterations);
  // Both violations are held to what the verification accepts (1e-4 on the step bound).
  setOption(a, "constr_viol_tol", 1e-4);
  setOption(a, "acceptable_constr_viol_tol", 1e-4);
  setOption(a, "max_iter", settings.max_iterations);
  setOption(a, "linear_solver", std::string("mumps"));
  // MUMPS' default workspace (+1000 %) costs more in allocation and page faults than the
  // factorisation of these small banded systems.
  setOption(a, "mumps_mem_percent", 100);
  // AMD ordering: on these banded KKT systems MUMPS' automatic choice cost 27 % more Ipopt time
  // (shelf_wide, 20 problems: 0.53 s against 0.39 s per problem).
  setOption(a, "mumps_pivot_order", 0);
  // No warm start: get_starting_point gives x only, so Ipopt would read multipliers nobody set.
  setOption(a, "warm_start_init_point", std::string("no"));
  // No options file: Ipopt would otherwise read ./ipopt.opt, and a stray file in the working
  // directory would change every solve without a trace in the recorded settings.
  if (app->Initialize("") != Ipopt::Solve_Succeeded)
    throw Error("optimizer: Ipopt failed to initialise");

  Ipopt::SmartPtr<TrajectoryNlp> nlp =
      new TrajectoryNlp(rows, world.robot(), path, std::move(lower), settings);
  Ipopt::ApplicationReturnStatus status;
  {
    // Debian's sequential MUMPS keeps Fortran module state: concurrent factorisations crash,
    // so solves are serialised across the threads of one process (worker processes, the
    // default, each have their own MUMPS and never wait here).
    static std::mutex mumps_mutex;
    std::lock_guard<std::mutex> lock(mumps_mutex);
    // max_cpu_s is the wall-clock time inside Ipopt, enforced through the NLP's intermediate
    // callback; waiting for another thread's solve does not count.
    const auto begin = std::chrono::steady_clock::now();
    nlp->setDeadline(begin + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(std::max(0.0, settings.max_cpu_s))));
    status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(nlp));
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    if (Ipopt::IsValid(stats)) out.iterations = stats->IterationCount();
    // The application owns MUMPS: its destructor ends the MUMPS instance (job -2), which must
    // not run beside another thread's factorisation either.
    app = nullptr;
  }
  out.status = mapStatus(status, nlp->stalled());
  out.ipopt_status = nlp->stalled() ? "Stalled_At_Best_Feasible" : statusText(status);
  out.path = nlp->result();
  out.objective = nlp->objective();
  out.best_feasible = nlp->returnedBestFeasible();
  out.evaluations = nlp->evaluations();
  out.configurations = rows.configurations();
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace fmp::expert
