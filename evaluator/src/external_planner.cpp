// External planners: candidates from the caller (fmp.evaluate's Python policy), fmp-N's choice.
#include "fmp/evaluator/external_planner.h"

#include <cctype>
#include <chrono>

#include "fmp/core/error.h"

namespace fmp::evaluator {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class ExternalPlanner : public Planner {
 public:
  ExternalPlanner(const PlannerSpec& spec, const PlannerConfig& config, Eigen::Index dof,
                  CandidateSource source)
      : spec_(spec), config_(config), dof_(dof), source_(std::move(source)) {
    config_.best_of_n.selection = spec.selection;
  }

  PlannerOutput plan(const Task& task, TaskWorld& world) override {
    PlannerOutput out;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<JointPath> candidates = source_(task, out.details);
    out.details["source_s"] = secondsSince(t0);
    checkCandidates(candidates, task, dof_);
    out.details["candidates"] = candidates.size();
    if (task.deadline.passed()) {
      out.outcome = PlanOutcome::Timeout;
      out.details["detail"] = "task deadline passed while the policy drew its candidates";
      return out;
    }
    const BestOfNResult sel =
        selectBestOfN(world.screen, candidates, task.goal_pose, config_.best_of_n, task.deadline);
    if (sel.stopped_at_deadline && !sel.satisfied) {
      out.outcome = PlanOutcome::Timeout;
      out.details["detail"] = "task deadline passed during best-of-N selection";
      return out;
    }
    out.outcome = PlanOutcome::Path;
    out.path = sel.path;
    if (spec_.goal_completion && sel.satisfied) {
      const auto tc = std::chrono::steady_clock::now();
      out.details["goal_completion"] = completeToGoal(
          world.judge, out.path, task.goal, config_.max_step_rad, config_.motion_resolution_rad);
      out.details["goal_completion_s"] = secondsSince(tc);
    }
    recordSelection(sel, out);
    return out;
  }

 private:
  PlannerSpec spec_;
  PlannerConfig config_;
  Eigen::Index dof_;
  CandidateSource source_;
};

}  // namespace

PlannerSpec externalPlannerSpec(const std::string& name, int candidates, nlohmann::json settings) {
  if (name.empty()) throw Error("planner name: empty (name the policy, e.g. \"mypolicy\")");
  for (char c : name) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
    if (!ok) {
      throw Error("planner name '" + name + "': character '" + std::string(1, c) +
                  "' (use letters, digits, '_', '.' and '-')");
    }
  }
  // A built-in planner's name, or a policy family's ("fmp-3", "gmm"), would share its labels.
  bool builtin = name == "fmp" || name == "dmp" || name == "gmm" || name == "det";
  for (const char* family : {"fmp-", "dmp-", "gmm-", "det-"})
    builtin = builtin || name.compare(0, 4, family) == 0;
  if (!builtin) {
    try {
      parsePlannerSpec(name);
      builtin = true;
    } catch (const Error&) {
    }
  }
  if (builtin) {
    throw Error("planner name '" + name +
                "': a built-in planner's name (fmp eval's labels); choose another");
  }
  if (candidates < 1)
    throw Error("planner " + name + ": n must be >= 1, got " + std::to_string(candidates));
  if (!settings.is_object())
    throw Error("planner " + name + ": settings must be a JSON object, got " + settings.dump());
  PlannerSpec spec;
  spec.kind = "external";
  spec.external_name = name;
  spec.external_settings = std::move(settings);
  spec.candidates = candidates;
  return spec;
}

void checkCandidates(std::vector<JointPath>& candidates, const Task& task, Eigen::Index dof,
                     double start_tolerance_rad) {
  if (candidates.empty()) throw Error("the policy returned no candidate (expected [N, K, dof])");
  for (size_t i = 0; i < candidates.size(); ++i) {
    JointPath& path = candidates[i];
    const std::string which = "candidate " + std::to_string(i);
    if (path.empty()) throw Error(which + " has no waypoint");
    for (size_t t = 0; t < path.size(); ++t) {
      if (path[t].size() != dof) {
        throw Error(which + ", waypoint " + std::to_string(t) + ": " +
                    std::to_string(path[t].size()) + " joint values, the robot has " +
                    std::to_string(dof));
      }
    }
    Eigen::Index joint = 0;
    const double off = (path.front() - task.start).cwiseAbs().maxCoeff(&joint);
    if (!(off <= start_tolerance_rad)) {
      throw Error(which + " starts " + std::to_string(off) +
                  " rad from the task's start at joint " + std::to_string(joint) + " (" +
                  std::to_string(path.front()[joint]) + " vs " + std::to_string(task.start[joint]) +
                  "): a candidate's first waypoint is the start configuration");
    }
    path.front() = task.start;
  }
}

std::unique_ptr<Planner> makeExternalPlanner(const PlannerSpec& spec, const PlannerConfig& config,
                                             Eigen::Index dof, CandidateSource source) {
  if (!spec.isExternal())
    throw Error("makeExternalPlanner: planner " + spec.label() + " is not external");
  if (!source) throw Error("makeExternalPlanner: planner " + spec.label() + " has no source");
  return std::make_unique<ExternalPlanner>(spec, config, dof, std::move(source));
}

}  // namespace fmp::evaluator
