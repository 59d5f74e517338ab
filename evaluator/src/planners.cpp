// Built-in evaluator planners: fmp-N (FlowPolicy + best-of-N), OMPL planners and the expert.
#include "fmp/evaluator/planners.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <type_traits>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/evaluator/metrics.h"
#include "fmp/expert/planner.h"
#include "fmp/policy/policy.h"

namespace fmp::evaluator {
namespace {

/// 0.5 -> "0.5", 0.25 -> "0.25", 0 -> "0": a label's number, at most three significant digits.
std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The Flow Motion Policy with best-of-N (N = 1 is FMP-1): sample N candidates in one batch,
/// then select with the collision world (paper Alg. 3).
class FmpPlanner : public Planner {
 public:
  FmpPlanner(const PlannerSpec& spec, const PlannerConfig& config, policy::FlowPolicy& policy)
      : spec_(spec), config_(config), policy_(policy) {
    config_.best_of_n.selection = spec.selection;
  }

  std::vector<JointPath> sampleCandidates(const Task& task, double& sample_s) override {
    policy::Candidates c = draw(task, nullptr);
    sample_s = c.times.total_s;
    return std::move(c.paths);
  }

  std::vector<JointPath> drawnCandidates(const Task& task, TaskWorld& world) override {
    return draw(task, spec_.guide ? &world.screen : nullptr).paths;
  }

  PlannerOutput plan(const Task& task, TaskWorld& world) override {
    const auto t0 = std::chrono::steady_clock::now();
    // A candidate that reaches the goal pose ends there (best-of-N truncates it there anyway),
    // so later policy calls roll out only the others.
    KinematicsData kin(world.screen.robot());
    const GoalTolerance tolerance = config_.best_of_n.goal;
    std::function<bool(const Eigen::VectorXd&)> reached;
    if (config_.policy_early_exit)
      reached = [&](const Eigen::VectorXd& q) {
        forwardKinematicsUnchecked(world.screen.robot(), kin, q);
        return goalError(endEffectorPose(world.screen.robot(), kin), task.goal_pose)
            .within(tolerance);
      };
    policy::Candidates drawn = draw(task, spec_.guide ? &world.screen : nullptr, reached);
    const std::vector<JointPath> candidates = std::move(drawn.paths);
    const double sampled_s = secondsSince(t0);
    PlannerOutput out;
    out.details["sample_s"] = sampled_s;
    out.details["policy_scene_encode_s"] = drawn.times.scene_encode_s;
    out.details["policy_rollout_s"] = drawn.times.rollout_s;
    out.details["policy_encode_s"] = drawn.times.encode_s;
    out.details["policy_head_s"] = drawn.times.head_s;
    if (spec_.guide) out.details["guidance_s"] = drawn.times.guidance_s;
    out.details["candidates"] = candidates.size();
    if (drawn.stopped_at_deadline) return stoppedAtDeadline(std::move(out), "sampling");
    if (candidates.empty()) {
      out.details["detail"] = "the policy returned no candidate";
      return out;
    }
    const BestOfNResult sel =
        selectBestOfN(world.screen, candidates, task.goal_pose, config_.best_of_n, task.deadline);
    if (sel.stopped_at_deadline && !sel.satisfied)
      return stoppedAtDeadline(std::move(out), "best-of-N selection");
    out.outcome = PlanOutcome::Path;
    out.path = sel.path;
    if (spec_.goal_completion && sel.satisfied) completeToGoal(out, world.judge, task.goal);
    recordSelection(sel, out);
    if (spec_.repair && !sel.satisfied) {
      RepairSettings repair = config_.repair;
      repair.budget_s = std::min(repair.budget_s, task.deadline.remainingS());
      const RepairOutcome r =
          repairCandidates(world.judge, world.screen, candidates, task.goal_pose, task.goal,
                           config_.best_of_n, repair, config_.expert.optimizer, datasetStep());
      out.details["repair_s"] = r.time_s;
      out.details["repair"] = {{"repaired", r.repaired},
                               {"candidate", r.candidate},
                               {"tried", r.tried},
                               {"eligible", r.eligible},
                               {"detail", r.detail}};
      if (r.repaired) out.path = r.path;
    }
    return out;
  }

  /// The task's deadline passed during `phase`: a timeout, with the times so far.
  static PlannerOutput stoppedAtDeadline(PlannerOutput out, const char* phase) {
    out.outcome = PlanOutcome::Timeout;
    out.details["detail"] = std::string("task deadline passed during ") + phase;
    return out;
  }

 private:
  /// The per-joint step of the model's training data (else the evaluator's): repaired and
  /// completed paths keep to it.
  double datasetStep() const {
    return policy_.maxStepRad() > 0 ? policy_.maxStepRad() : config_.max_step_rad;
  }

  /// Goal completion of the chosen path (timed with the planner).
  void completeToGoal(PlannerOutput& out, CollisionWorld& judge,
                      const Eigen::VectorXd& goal) const {
    const auto t0 = std::chrono::steady_clock::now();
    out.details["goal_completion"] = evaluator::completeToGoal(judge, out.path, goal, datasetStep(),
                                                               config_.motion_resolution_rad);
    out.details["goal_completion_s"] = secondsSince(t0);
  }

  /// N candidates; with `guide`, the sampler's last Euler steps follow the clearance cost on it.
  /// `done`: the sampler's early exit (SampleSettings::done), or none.
  policy::Candidates draw(const Task& task, CollisionChecker* guide,
                          std::function<bool(const Eigen::VectorXd&)> done = nullptr) {
    policy::PolicyQuery query;
    query.start = task.start;
    query.goal = task.goal;
    if (task.scene_points) query.scene_points = *task.scene_points;
    policy::SampleSettings s;
    s.candidates = spec_.candidates;
    s.flow_steps = spec_.flow_steps;
    s.denoise_steps = spec_.denoise_steps;
    s.noise_scale = spec_.noise_scale;
    s.rollout_steps = config_.rollout_steps;
    s.seed = task.seed;
    s.deadline = task.deadline;
    s.done = std::move(done);
    if (guide) {
      const GuidanceSettings& g = config_.guidance;
      s.guidance.steps = g.steps;
      s.guidance.weight = g.weight;
      s.guidance.waypoint_space = g.waypoint_space;
      s.guidance.cost = [guide, g](const Eigen::MatrixXd& q, Eigen::MatrixXd& grad) {
        return clearanceCost(*guide, q, g.safety_distance_m, g.include_self, &grad);
      };
    }
    return policy_.sample(query, s);
  }

  PlannerSpec spec_;
  PlannerConfig config_;
  policy::FlowPolicy& policy_;
};

/// An OMPL planner (rrtc, bitstar, ...) with the screen checker for states and motions, its path
/// interpolated to the dataset's step before it is returned.
class OmplPlanner : public Planner {
 public:
  OmplPlanner(const PlannerSpec& spec, const PlannerConfig& config)
      : spec_(spec), config_(config) {}

  PlannerOutput plan(const Task& task, TaskWorld& world) override {
    expert::PlannerSettings s;
    s.planner = spec_.kind;
    s.motion_resolution_rad = config_.motion_resolution_rad;
    s.shortcut_iterations = config_.shortcut_iterations;
    s.deadline = task.deadline;
    PlannerOutput out;
    double plan_s = 0, simplify_s = 0;
    std::string status = "timeout";
    // The returned path is checked as the judge will check it (Bullet at every waypoint of the
    // interpolated path and along each of its segments at the judge's step). The planner's own
    // motion checks sample its segments at other points, so a path can graze an obstacle
    // between them (0.03-0.6 mm deep where it happened); such a path is not returned, the
    // planner plans again with a new seed in what is left of its time limit. The checks are not
    // planning work: the evaluator leaves their time (screen_check_s) out of T.
    for (int attempt = 0;; ++attempt) {
      s.time_limit_s = config_.time_limit_s - plan_s - simplify_s;
      if (attempt > 0 && s.time_limit_s <= 0) {
        out.outcome = PlanOutcome::Timeout;
        break;
      }
      s.seed = attempt == 0 ? task.seed : deriveSeed(task.seed, {static_cast<uint64_t>(attempt)});
      const expert::PlanResult r = expert::planPath(world.screen, task.start, task.goal, s);
      plan_s += r.plan_time_s;
      simplify_s += r.simplify_time_s;
      status = expert::planStatusName(r.status);
      if (r.status == expert::PlanStatus::Timeout) {
        out.outcome = PlanOutcome::Timeout;
        break;
      }
      if (r.status != expert::PlanStatus::Solved) break;  // invalid start or goal: no path
      JointPath path = interpolateToMaxStep(r.simplified, config_.max_step_rad);
      const auto tc = std::chrono::steady_clock::now();
      const bool judged_free =
          !firstJudgedCollision(world.judge, path, config_.motion_resolution_rad).found;
      out.screen_check_s += secondsSince(tc);
      if (!judged_free) {
        ++out.screen_rejected;
        continue;
      }
      out.outcome = PlanOutcome::Path;
      out.details["vertices"] = r.simplified.size();
      out.path = std::move(path);
      break;
    }
    out.details["plan_s"] = plan_s;
    out.details["simplify_s"] = simplify_s;
    out.details["planner_status"] = status;
    out.details["screen_rejected"] = out.screen_rejected;
    out.details["screen_check_s"] = out.screen_check_s;
    return out;
  }

 private:
  PlannerSpec spec_;
  PlannerConfig config_;
};

/// The expert (OMPL seed -> Ipopt -> verification), the analogue of the paper's optimisation
/// baseline.
class ExpertPlanner : public Planner {
 public:
  explicit ExpertPlanner(const PlannerConfig& config) : config_(config) {}

  PlannerOutput plan(const Task& task, TaskWorld& world) override {
    // The task's deadline caps the expert's own problem budget (planning and Ipopt both keep it).
    expert::ExpertSettings settings = config_.expert;
    settings.problem_timeout_s = std::min(settings.problem_timeout_s, task.deadline.remainingS());
    const expert::ExpertResult r =
        expert::solveExpert(world.judge, world.screen, task.start, task.goal, settings, task.seed);
    PlannerOutput out;
    out.details = {{"expert_status", expert::expertStatusName(r.status)},
                   {"detail", r.detail},
                   {"attempts", r.attempts},
                   {"ipopt_iterations", r.ipopt_iterations},
                   {"plan_s", r.plan_s},
                   {"simplify_s", r.simplify_s},
                   {"optimize_s", r.optimize_s},
                   {"verify_s", r.verify_s},
                   {"screen_rejected", r.screen_rejected}};
    out.screen_rejected = r.screen_rejected;
    switch (r.status) {
      case expert::ExpertStatus::Success:
        out.outcome = PlanOutcome::Path;
        out.path = r.path;
        break;
      case expert::ExpertStatus::Timeout:
        out.outcome = PlanOutcome::Timeout;
        break;
      case expert::ExpertStatus::Error:
        throw Error("expert: " + r.detail);
      default:
        out.outcome = PlanOutcome::NoPath;
        break;
    }
    return out;
  }

 private:
  PlannerConfig config_;
};

bool isOmplPlanner(const std::string& name) {
  for (const std::string& p : expert::availablePlanners()) {
    if (p == name) return true;
  }
  return false;
}

}  // namespace

std::string completeToGoal(CollisionWorld& judge, JointPath& path, const Eigen::VectorXd& goal,
                           double max_step_rad, double resolution_rad) {
  if (path.empty()) throw Error("goal completion: empty path");
  const Eigen::VectorXd end = path.back();
  if ((end - goal).cwiseAbs().maxCoeff() <= 1e-12) return "at_goal";
  if (!judge.segmentFree(end, goal, resolution_rad)) return "segment_in_collision";
  const JointPath tail = interpolateToMaxStep({end, goal}, max_step_rad);
  path.insert(path.end(), tail.begin() + 1, tail.end());
  return "joined";
}

void recordSelection(const BestOfNResult& sel, PlannerOutput& out) {
  out.candidates_checked = sel.candidates_checked;
  out.configurations_checked = sel.configurations_checked;
  out.details["check_s"] = sel.check_s;
  out.details["chosen"] = sel.chosen;
  out.details["satisfied"] = sel.satisfied;
  out.details["configurations_checked"] = sel.configurations_checked;
  nlohmann::json costs = nlohmann::json::array(), goals = nlohmann::json::array();
  for (const CandidateCheck& c : sel.checks) {
    costs.push_back(c.cost);
    goals.push_back(c.goal_waypoint);
  }
  out.details["costs"] = costs;
  out.details["goal_waypoints"] = goals;
}

std::vector<JointPath> Planner::sampleCandidates(const Task&, double&) {
  throw Error("this planner does not sample candidate sets (the diversity study needs fmp-N)");
}

std::vector<JointPath> Planner::drawnCandidates(const Task&, TaskWorld&) {
  throw Error("this planner draws no candidate set (only fmp-N planners do)");
}

std::string PlannerSpec::label() const {
  if (isExternal()) {
    std::string s = external_name + "-" + std::to_string(candidates);
    if (!goal_completion) s += "@truncated";
    if (selection != Selection::FirstValid) s += std::string("+") + selectionName(selection);
    if (checker != CheckerKind::Spheres) s += std::string("@") + checkerKindName(checker);
    return s;
  }
  if (!isPolicy())
    return checker == CheckerKind::Spheres ? kind : kind + "@" + checkerKindName(checker);
  std::string s = family + "-" + std::to_string(candidates);
  if (family == "fmp" && flow_steps != 20) s += "@fs" + std::to_string(flow_steps);
  if (family == "dmp" && denoise_steps != 0) s += "@ds" + std::to_string(denoise_steps);
  if (noise_scale != 1.0) s += "@ns" + shortNumber(noise_scale);
  if (!goal_completion) s += "@truncated";
  if (selection != Selection::FirstValid) s += std::string("+") + selectionName(selection);
  if (guide) s += "+guide";
  if (repair) s += "+opt";
  if (checker != CheckerKind::Spheres) s += std::string("@") + checkerKindName(checker);
  return s;
}

namespace {

const std::vector<std::pair<std::string, std::string>>& policyFamilies() {
  static const std::vector<std::pair<std::string, std::string>> families{
      {"fmp", "flow"}, {"dmp", "diffusion"}, {"gmm", "gmm"}, {"det", "regression"}};
  return families;
}

}  // namespace

std::string headOfFamily(const std::string& family) {
  for (const auto& [f, head] : policyFamilies())
    if (f == family) return head;
  throw Error("unknown policy family '" + family + "' (fmp, dmp, gmm or det)");
}

void checkModelHead(const PlannerSpec& spec, const std::string& model_head,
                    const std::string& model_path) {
  if (!spec.isPolicy() || headOfFamily(spec.family) == model_head) return;
  std::string fits = "none";
  for (const auto& [f, head] : policyFamilies())
    if (head == model_head) fits = f + "-N";
  throw Error("--planner " + spec.label() + " samples a " + headOfFamily(spec.family) +
              " head, but " + model_path + " has a " + model_head + " head (use " + fits +
              " with this model)");
}

namespace {

/// A label's parts after its base ("fmp-10@fs5+guide" -> "@fs5", "+guide"), each with its mark.
/// A '+' inside a number ("@ns1e+03") does not start a part.
std::vector<std::string> labelParts(const std::string& rest) {
  std::vector<std::string> parts;
  size_t begin = 0;
  for (size_t i = 1; i <= rest.size(); ++i) {
    const bool end = i == rest.size();
    const bool exponent =
        !end && rest[i] == '+' && rest[i - 1] == 'e' && rest.compare(begin, 3, "@ns") == 0;
    if (end || ((rest[i] == '@' || rest[i] == '+') && !exponent)) {
      parts.push_back(rest.substr(begin, i - begin));
      begin = i;
    }
  }
  return parts;
}

/// The number after a part's prefix ("@fs5" -> 5), or nothing when the rest is not one number.
template <class T>
std::optional<T> partNumber(const std::string& part, size_t prefix) {
  const std::string digits = part.substr(prefix);
  size_t used = 0;
  T value{};
  try {
    if constexpr (std::is_integral_v<T>) {
      value = std::stoi(digits, &used);
    } else {
      value = std::stod(digits, &used);
    }
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (digits.empty() || used != digits.size()) return std::nullopt;
  return value;
}

/// The parts a policy label may have, in the order PlannerSpec::label writes them.
enum class LabelPart {
  FlowSteps,
  DenoiseSteps,
  NoiseScale,
  Truncated,
  Selection,
  Guide,
  Opt,
  Checker
};

const char* const kPolicyPartOrder =
    "@fs<steps>, @ds<steps>, @ns<scale>, @truncated, +min-cost, +guide, +opt, @bullet";

/// Sets the part `part` of policy label `text` in `spec`; returns which part it was.
LabelPart readPolicyPart(const std::string& text, const std::string& part, PlannerSpec& spec) {
  const auto bad = [&](const std::string& why) {
    return Error("--planner " + text + ": '" + part + "': " + why);
  };
  if (part.rfind("@fs", 0) == 0) {
    if (spec.family != "fmp") throw bad("@fs sets the flow head's Euler steps (fmp-N only)");
    const auto v = partNumber<int>(part, 3);
    if (!v || *v < 1) throw bad("expected @fs<Euler steps>, a positive integer");
    spec.flow_steps = *v;
    return LabelPart::FlowSteps;
  }
  if (part.rfind("@ds", 0) == 0) {
    if (spec.family != "dmp")
      throw bad("@ds sets the diffusion head's denoising steps (dmp-N only)");
    const auto v = partNumber<int>(part, 3);
    if (!v || *v < 0) throw bad("expected @ds<denoising steps>, an integer >= 0");
    spec.denoise_steps = *v;
    return LabelPart::DenoiseSteps;
  }
  if (part.rfind("@ns", 0) == 0) {
    const auto v = partNumber<double>(part, 3);
    if (!v || !(*v >= 0)) throw bad("expected @ns<noise scale>, a number >= 0");
    spec.noise_scale = *v;
    return LabelPart::NoiseScale;
  }
  if (part == "@truncated") {
    spec.goal_completion = false;
    return LabelPart::Truncated;
  }
  if (part == "+guide") {
    if (spec.family != "fmp")
      throw Error("--planner " + text +
                  ": +guide steers the flow head's Euler steps (fmp-N+guide only)");
    spec.guide = true;
    return LabelPart::Guide;
  }
  if (part == "+opt") {
    spec.repair = true;
    return LabelPart::Opt;
  }
  if (part[0] == '+') {
    try {
      spec.selection = parseSelection(part.substr(1));
    } catch (const Error&) {
      throw bad("unknown suffix (" + spec.family + "-N takes " + kPolicyPartOrder + ")");
    }
    return LabelPart::Selection;
  }
  try {
    spec.checker = parseCheckerKind(part.substr(1));
  } catch (const Error&) {
    throw bad("unknown suffix (" + spec.family + "-N takes " + kPolicyPartOrder + ")");
  }
  return LabelPart::Checker;
}

/// fmp-N, dmp-N, gmm-N, det-1 (and "fmp", fmp-1) with the parts after `base`.
PlannerSpec parsePolicyLabel(const std::string& text, const std::string& base,
                             const std::string& rest) {
  PlannerSpec spec;
  spec.kind = "fmp";
  spec.family = base.substr(0, 3);
  if (base != "fmp") {
    const auto n = partNumber<int>(base, 4);
    if (!n || *n < 1) {
      throw Error("--planner " + text + ": expected " + spec.family +
                  "-N with N a positive integer (e.g. " + spec.family + "-1, " + spec.family +
                  "-100)");
    }
    spec.candidates = *n;
  }
  if (spec.family == "det" && spec.candidates != 1)
    throw Error("--planner " + text +
                ": the regression head is deterministic, so its N candidates would be one path N "
                "times and best-of-N has nothing to choose (use det-1)");
  std::optional<std::pair<LabelPart, std::string>> last;
  for (const std::string& part : labelParts(rest)) {
    const LabelPart which = readPolicyPart(text, part, spec);
    if (last && which <= last->first) {
      throw Error("--planner " + text + ": '" + part + "' after '" + last->second +
                  "' (a label's parts go once each, in the order " + kPolicyPartOrder + ")");
    }
    last = {which, part};
  }
  return spec;
}

}  // namespace

PlannerSpec parsePlannerSpec(const std::string& text) {
  const size_t mark = text.find_first_of("@+");
  const std::string base = text.substr(0, mark);
  const std::string rest = mark == std::string::npos ? "" : text.substr(mark);
  bool policy = base == "fmp";
  for (const auto& [f, head] : policyFamilies()) policy = policy || base.rfind(f + "-", 0) == 0;
  if (policy) return parsePolicyLabel(text, base, rest);
  if (base == "expert" || isOmplPlanner(base)) {
    PlannerSpec spec;
    spec.kind = base;
    if (rest.empty()) return spec;
    if (rest[0] == '@' && rest.find_first_of("@+", 1) == std::string::npos) {
      try {
        spec.checker = parseCheckerKind(rest.substr(1));
        return spec;
      } catch (const Error&) {
      }
    }
    throw Error("--planner " + text + ": '" + rest + "': unknown suffix (" + base +
                " takes @bullet or @spheres, the hot-loop checker)");
  }
  std::string names = "fmp-N, dmp-N, gmm-N, det-1, expert";
  for (const std::string& p : expert::availablePlanners()) names += ", " + p;
  throw Error("--planner " + text + ": unknown planner (choose one of " + names + ")");
}

std::vector<PlannerSpec> expandSweep(const std::vector<PlannerSpec>& planners,
                                     const PlannerSweep& sweep) {
  std::vector<PlannerSpec> out;
  const auto add = [&out](const PlannerSpec& p) {
    const std::string label = p.label();
    for (const PlannerSpec& q : out)
      if (q.label() == label) return;
    out.push_back(p);
  };
  // A sweep's values, or the planner's own value when the sweep leaves it.
  const auto valuesOr = [](const auto& values, auto own) {
    return values.empty() ? std::vector<decltype(own)>{own} : values;
  };
  for (const PlannerSpec& planner : planners) {
    for (CheckerKind checker : valuesOr(sweep.checkers, planner.checker)) {
      PlannerSpec base = planner;
      base.checker = checker;
      if (!base.isPolicy()) {
        add(base);
        continue;
      }
      const std::vector<int> n_list = base.family == "det"
                                          ? std::vector<int>{base.candidates}
                                          : valuesOr(sweep.candidates, base.candidates);
      // Each family sweeps its own sampler's steps.
      const std::vector<int> fs_list = base.family == "fmp"
                                           ? valuesOr(sweep.flow_steps, base.flow_steps)
                                           : std::vector<int>{base.flow_steps};
      const std::vector<int> ds_list = base.family == "dmp"
                                           ? valuesOr(sweep.denoise_steps, base.denoise_steps)
                                           : std::vector<int>{base.denoise_steps};
      for (Selection selection : valuesOr(sweep.selections, base.selection)) {
        for (int n : n_list) {
          for (int fs : fs_list) {
            for (int ds : ds_list) {
              for (double scale : valuesOr(sweep.noise_scales, base.noise_scale)) {
                for (bool gc : valuesOr(sweep.goal_completion, base.goal_completion)) {
                  PlannerSpec p = base;
                  p.selection = selection;
                  p.candidates = n;
                  p.flow_steps = fs;
                  p.denoise_steps = ds;
                  p.noise_scale = scale;
                  p.goal_completion = gc;
                  add(p);
                }
              }
            }
          }
        }
      }
    }
  }
  return out;
}

nlohmann::json PlannerSettings::labelJson(const PlannerSpec& spec) { return spec.label(); }

void PlannerSettings::readLabel(const nlohmann::json& j, PlannerSpec& spec) {
  if (!j.is_string()) throw Error("expected a planner label, got " + j.dump());
  // An external planner's label is its own name's; its fields after the label say the rest.
  if (spec.isExternal()) return;
  spec = parsePlannerSpec(j.get<std::string>());
}

CheckerKind PlannerSettings::parseChecker(const std::string& name) {
  return parseCheckerKind(name, "checker");
}

const char* PlannerSettings::guidanceSpaceName(bool waypoint_space) {
  return waypoint_space ? "waypoints" : "increments";
}

bool PlannerSettings::parseGuidanceSpace(const std::string& name) {
  if (name == "waypoints") return true;
  if (name == "increments") return false;
  throw Error("unknown guidance space '" + name + "' (waypoints or increments)");
}

nlohmann::json PlannerSettings::optimizerJson(const expert::ExpertSettings& expert) {
  return expert.toJson()["optimizer"];
}

void PlannerSettings::readOptimizer(const nlohmann::json& j, expert::ExpertSettings& expert) {
  nlohmann::json all = expert.toJson();
  all["optimizer"] = j;
  expert = expert::ExpertSettings::fromJson(all);
}

nlohmann::json PlannerSettings::expertJson(const PlannerSettings& s) {
  expert::ExpertSettings e = s.config.expert;
  e.checker = s.spec.checker;
  return e.toJson();
}

void PlannerSettings::readExpert(const nlohmann::json& j, PlannerSettings& s) {
  s.config.expert = expert::ExpertSettings::fromJson(j);
}

nlohmann::json plannerSettingsJson(const PlannerSpec& spec, const PlannerConfig& config) {
  return settings::toJson(PlannerSettings{spec, config});
}

PlannerSettings readPlannerSettings(const nlohmann::json& j, const std::string& where) {
  return settings::fromJson<PlannerSettings>(j, where);
}

WorkerResources::WorkerResources() = default;
WorkerResources::~WorkerResources() = default;
WorkerResources::WorkerResources(WorkerResources&&) noexcept = default;
WorkerResources& WorkerResources::operator=(WorkerResources&&) noexcept = default;

std::unique_ptr<Planner> makeBuiltinPlanner(const PlannerSpec& spec, const PlannerConfig& config,
                                            WorkerResources& worker) {
  if (spec.isPolicy()) {
    if (!worker.policy) {
      if (config.model_path.empty()) throw Error("planner " + spec.label() + " needs --model");
      worker.policy = policy::FlowPolicy::load(config.model_path, *worker.robot, config.device);
    }
    checkModelHead(spec, worker.policy->head(), config.model_path);
    return std::make_unique<FmpPlanner>(spec, config, *worker.policy);
  }
  if (spec.kind == "expert") {
    PlannerConfig c = config;
    c.expert.checker = spec.checker;
    return std::make_unique<ExpertPlanner>(c);
  }
  if (isOmplPlanner(spec.kind)) return std::make_unique<OmplPlanner>(spec, config);
  throw Error("planner '" + spec.kind + "': no built-in implementation");
}

}  // namespace fmp::evaluator
