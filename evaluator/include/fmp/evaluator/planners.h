// The planners the evaluator compares, behind one interface: fmp-N, OMPL (rrtc, bitstar, ...),
// expert.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/core/collision_world.h"
#include "fmp/core/deadline.h"
#include "fmp/core/path_metrics.h"
#include "fmp/core/settings_fields.h"
#include "fmp/evaluator/best_of_n.h"
#include "fmp/evaluator/guidance.h"
#include "fmp/expert/expert.h"

namespace fmp::policy {
class FlowPolicy;
}

namespace fmp::evaluator {

/// One held-out planning task, in the robot base frame. The world's obstacles are already the
/// task's scene when a planner sees it.
struct Task {
  int64_t problem_id{0};
  int64_t scene_id{0};
  std::string family;
  Eigen::VectorXd start;
  Eigen::VectorXd goal;
  Eigen::Isometry3d goal_pose{Eigen::Isometry3d::Identity()};  ///< base_T_tip of the goal
  const std::vector<Eigen::Vector3f>* scene_points{nullptr};   ///< the scene's point cloud
  uint64_t seed{0};  ///< derived from (eval seed, problem id); the planner's only randomness
  /// When the task's time is up (its start + the task timeout): the built-in planners look at
  /// it between their steps and return PlanOutcome::Timeout with what they had.
  Deadline deadline;
};

enum class PlanOutcome { Path, NoPath, Timeout };

/// What a planner hands back; the evaluator measures the path itself.
struct PlannerOutput {
  PlanOutcome outcome{PlanOutcome::NoPath};
  JointPath path;             ///< the chosen path (empty unless outcome is Path)
  int candidates_checked{0};  ///< best-of-N candidates examined (0 for planners without candidates)
  int64_t configurations_checked{0};  ///< collision-world distance queries spent on selection
  /// Seconds of the call that were not planning (an OMPL planner's Bullet check of the path it
  /// returns, at the judge's points): the evaluator leaves them out of T. Also in details.
  double screen_check_s{0.0};
  /// Paths or candidates the planner's own checks passed and that check rejected: an OMPL path
  /// grazing an obstacle between the planner's samples (it plans again), or what a screen let
  /// through.
  int screen_rejected{0};
  nlohmann::json details = nlohmann::json::object();  ///< time split, solver detail, costs
};

/// Records a best-of-N selection in `out` as fmp-N and external planners store it: the
/// candidate and configuration counters, and details check_s, chosen, satisfied,
/// configurations_checked, costs and goal_waypoints.
void recordSelection(const BestOfNResult& sel, PlannerOutput& out);

/// The two collision tiers a planner sees, both holding the task's scene.
struct TaskWorld {
  CollisionWorld& judge;     ///< Bullet, exact: what the evaluator's SR decision uses
  CollisionChecker& screen;  ///< the hot loops' checker (`--checker`; may be `judge` itself)
};

/// A planner instance lives in one worker thread and may keep state across tasks (e.g. a loaded
/// policy). plan() may throw; the evaluator records the task as `error` and goes on.
class Planner {
 public:
  virtual ~Planner() = default;
  virtual PlannerOutput plan(const Task& task, TaskWorld& world) = 0;
  /// N candidate paths for the diversity study (each starting at the task's start), with the
  /// sampling time in `sample_s`. Planners without candidates throw fmp::Error.
  virtual std::vector<JointPath> sampleCandidates(const Task& task, double& sample_s);
  /// The N candidates plan() draws for `task` before it selects (guided when the planner
  /// guides), for `fmp view`'s candidate fans. Planners without candidates throw fmp::Error.
  virtual std::vector<JointPath> drawnCandidates(const Task& task, TaskWorld& world);
};

/// A planner as named on the command line and in eval_runs.planner.
struct PlannerSpec {
  std::string kind;  ///< "fmp" (every learned policy), "expert" or an OMPL planner name ("rrtc",
                     ///< "bitstar", ...)
  /// The learned policy's name, after its model's head: "fmp" (flow), "dmp" (diffusion), "gmm"
  /// (Gaussian mixture) or "det" (regression, N = 1 only).
  std::string family{"fmp"};
  int candidates{1};   ///< N (fmp only)
  int flow_steps{20};  ///< Euler steps (the flow head)
  int denoise_steps{
      0};  ///< denoising steps of the diffusion head (0: the model's DDPM steps; fewer: DDIM)
  double noise_scale{
      1.0};  ///< fmp only: the initial noise's standard deviation (policy::SampleSettings)
  Selection selection{Selection::FirstValid};  ///< fmp only
  bool guide{
      false};  ///< fmp only: clearance guidance of the last Euler steps (PlannerConfig::guidance)
  bool repair{
      false};  ///< fmp only: optimiser repair when no candidate is valid (PlannerConfig::repair)
  /// fmp only: the chosen candidate, truncated where it reaches the goal region (Alg. 2), gets a
  /// final joint-space segment to the goal configuration when Bullet finds that segment free;
  /// false is the paper's protocol (label suffix "@truncated").
  bool goal_completion{true};
  CheckerKind checker{CheckerKind::Spheres};  ///< hot-loop checker (best-of-N screen, OMPL, expert)
  /// kind "external" (a planner whose candidates come from outside fmp, e.g. a Python policy
  /// through fmp.evaluate; external_planner.h): its name, labelled "<name>-N", and its own
  /// settings, stored and hashed with its eval run.
  std::string external_name;
  nlohmann::json external_settings = nlohmann::json::object();

  bool isPolicy() const { return kind == "fmp"; }
  bool isExternal() const { return kind == "external"; }
  /// The label, parts in this order (each only when not the default):
  ///   policies: <family>-N, @fs<flow steps> (fmp), @ds<denoise steps> (dmp), @ns<noise scale>
  ///   (three significant digits), @truncated (no goal completion), +min-cost, +guide (fmp),
  ///   +opt, @bullet (the Bullet hot-loop checker instead of the default spheres): "fmp-100",
  ///   "fmp-100@fs5", "dmp-100@ds10", "gmm-100", "det-1", "fmp-1@ns0.5", "fmp-100@truncated",
  ///   "fmp-100+min-cost", "fmp-100+guide+opt", "fmp-10@fs5@ns0.5@truncated+min-cost+guide@bullet";
  ///   OMPL and expert: "rrtc", "rrtc@bullet", "expert";
  ///   external: "<name>-N", then @truncated, +min-cost, @bullet.
  /// parsePlannerSpec reads every built-in form back.
  std::string label() const;
};

/// Goal completion: appends to `path` the joint-space segment from its last waypoint to `goal`,
/// interpolated at `max_step_rad`, when Bullet (`judge`) finds it free at `resolution_rad`.
/// Returns "joined", "segment_in_collision" (path unchanged) or "at_goal" (nothing to add).
std::string completeToGoal(CollisionWorld& judge, JointPath& path, const Eigen::VectorXd& goal,
                           double max_step_rad, double resolution_rad);

/// Parses a built-in planner's label (PlannerSpec::label: "fmp-N", "fmp" for fmp-1, "dmp-N",
/// "gmm-N", "det-1", "expert", an OMPL planner name, each with the suffixes label writes), so
/// that parsePlannerSpec(spec.label()) == spec for every built-in spec whose noise scale has at
/// most three significant digits. Throws fmp::Error "--planner <text>: <the bad part>: <why>"
/// for a label it cannot read (an unknown planner, a suffix out of order, twice or for another
/// family, a bad number).
PlannerSpec parsePlannerSpec(const std::string& text);

/// The sweeps of one evaluation (fmp eval's --n, --flow-steps, ...): each list holds the values
/// to run; an empty list keeps the value each planner's label gives.
struct PlannerSweep {
  std::vector<int> candidates;        ///< N: fmp, dmp and gmm planners (det-1 stays 1)
  std::vector<int> flow_steps;        ///< the fmp family's Euler steps
  std::vector<int> denoise_steps;     ///< the dmp family's denoising steps
  std::vector<double> noise_scales;   ///< every policy
  std::vector<bool> goal_completion;  ///< every policy: true (on), false (@truncated)
  std::vector<CheckerKind> checkers;  ///< every planner
  std::vector<Selection> selections;  ///< every policy
};

/// Every combination of `sweep`'s values for each of `planners`, in the order planner, checker,
/// N, flow steps, denoise steps, noise scale, goal completion (the last varying fastest); a
/// spec whose label came before is left out.
std::vector<PlannerSpec> expandSweep(const std::vector<PlannerSpec>& planners,
                                     const PlannerSweep& sweep);

/// The model head a policy family needs: fmp -> flow, dmp -> diffusion, gmm -> gmm, det ->
/// regression.
std::string headOfFamily(const std::string& family);
/// Throws fmp::Error when the model's head is not the one `spec`'s family needs (naming both
/// and the family that fits the model).
void checkModelHead(const PlannerSpec& spec, const std::string& model_head,
                    const std::string& model_path);

/// Settings shared by the planners of one evaluation; stored with every eval run.
struct PlannerConfig {
  BestOfNSettings best_of_n;
  int rollout_steps{0};  ///< fmp: waypoints after the start; 0 = the model's default
  /// fmp-N: a candidate that reaches the goal pose is not rolled out further (its path ends
  /// there, where best-of-N truncates it anyway; SampleSettings::done). Off only to measure
  /// what it saves; stored in the settings only when off.
  bool policy_early_exit{true};
  std::string model_path;  ///< fmp: the trained model
  std::string device{"cpu"};
  double time_limit_s{
      5.0};  ///< OMPL planners' time limit (matched to the learned planners' budget)
  int shortcut_iterations{0};  ///< OMPL: 0 keeps the planner's raw path, as the paper's baselines
  double motion_resolution_rad{0.01};
  double max_step_rad{kDefaultMaxStepRad};  ///< classical paths are interpolated to this step
                                            ///< before they are returned
  expert::ExpertSettings expert;  ///< the `expert` planner (OMPL seed + Ipopt); its optimizer
                                  ///< settings also repair (+opt)
  GuidanceSettings guidance;      ///< fmp-N+guide
  RepairSettings repair;          ///< fmp-N+opt
};

/// A planner spec with the shared settings it runs under, as eval_runs.settings_json holds them.
/// Its field list is the one place that names what is stored of a planner: each kind stores
/// the spec and the part of the config that determines its results. The JSON of every spec
/// made before the list existed is kept byte for byte (tests/data/eval), so config hashes match.
struct PlannerSettings {
  PlannerSpec spec;
  PlannerConfig config;

  template <class Self, class Visit>
  static void fields(Self& s, Visit&& visit) {
    auto& p = s.spec;
    auto& c = s.config;
    // Read first: the label sets the whole spec (guide and repair are stored by it alone), the
    // fields after it agree with it or refine it (the exact noise scale).
    visit("/kind", p.kind);
    visit("/planner", settings::coded(p, labelJson, readLabel));
    visit("/checker", settings::named(p.checker, checkerKindName, parseChecker));
    const auto policy = [&p] { return p.isPolicy(); };
    const auto external = [&p] { return p.isExternal(); };
    const auto ompl = [&p] { return !p.isPolicy() && !p.isExternal() && p.kind != "expert"; };
    visit("/family", p.family, policy() && p.family != "fmp");  // absent: fmp (older hashes)
    visit("/name", p.external_name, external());
    visit("/candidates", p.candidates, policy() || external());
    visit("/flow_steps", p.flow_steps, policy());
    visit("/denoise_steps", p.denoise_steps, policy() && p.family == "dmp");
    visit("/noise_scale", p.noise_scale, policy());
    visit("/selection", settings::named(p.selection, selectionName, parseSelection),
          policy() || external());
    visit("/rollout_steps", c.rollout_steps, policy());
    visit("/early_exit", c.policy_early_exit, policy() && !c.policy_early_exit);  // absent: on
    visit("/safety_distance_m", c.best_of_n.safety_distance_m, policy() || external());
    visit("/include_self", c.best_of_n.include_self, policy() || external());
    visit("/reached_goal/position_m", c.best_of_n.goal.position_m, policy() || external());
    visit("/reached_goal/angle_rad", c.best_of_n.goal.angle_rad, policy() || external());
    visit("/device", c.device, policy());
    visit("/goal_completion", p.goal_completion, policy() || external());
    visit("/guidance/steps", c.guidance.steps, policy() && p.guide);
    visit("/guidance/weight", c.guidance.weight, policy() && p.guide);
    visit("/guidance/safety_distance_m", c.guidance.safety_distance_m, policy() && p.guide);
    visit("/guidance/include_self", c.guidance.include_self, policy() && p.guide);
    visit("/guidance/space",
          settings::named(c.guidance.waypoint_space, guidanceSpaceName, parseGuidanceSpace),
          policy() && p.guide);
    visit("/repair/candidates", c.repair.candidates, policy() && p.repair);
    visit("/repair/budget_s", c.repair.budget_s, policy() && p.repair);
    visit("/repair/optimizer", settings::coded(c.expert, optimizerJson, readOptimizer),
          policy() && p.repair);
    visit("/policy_settings", p.external_settings, external());
    visit("/expert", settings::coded(s, expertJson, readExpert), p.kind == "expert");
    visit("/time_limit_s", c.time_limit_s, ompl());
    visit("/shortcut_iterations", c.shortcut_iterations, ompl());
    visit("/motion_resolution_rad", c.motion_resolution_rad, ompl() || external());
    visit("/max_step_rad", c.max_step_rad, ompl() || external());
  }

 private:
  // The stored forms of the fields that are not plain values.
  static nlohmann::json labelJson(const PlannerSpec& spec);
  static void readLabel(const nlohmann::json& j, PlannerSpec& spec);
  static CheckerKind parseChecker(const std::string& name);
  static const char* guidanceSpaceName(bool waypoint_space);
  static bool parseGuidanceSpace(const std::string& name);
  static nlohmann::json optimizerJson(const expert::ExpertSettings& expert);
  static void readOptimizer(const nlohmann::json& j, expert::ExpertSettings& expert);
  static nlohmann::json expertJson(const PlannerSettings& s);
  static void readExpert(const nlohmann::json& j, PlannerSettings& s);
};

/// The settings of `spec` that determine its results, as JSON (hashed into eval_runs.config_hash):
/// PlannerSettings' field list.
nlohmann::json plannerSettingsJson(const PlannerSpec& spec, const PlannerConfig& config);

/// The spec and settings of a stored planner (eval_runs.settings_json; other keys are ignored);
/// a setting the JSON lacks keeps its default. Throws fmp::Error "<where>: <path>: ..." for a
/// value it cannot read, the label's error for a built-in label it cannot parse.
PlannerSettings readPlannerSettings(const nlohmann::json& j, const std::string& where);

/// Per-worker resources the built-in planners share: the policy is loaded once per worker.
struct WorkerResources {
  const RobotModel* robot{nullptr};
  std::unique_ptr<policy::FlowPolicy> policy;  ///< loaded lazily by the first fmp planner
  WorkerResources();
  ~WorkerResources();
  WorkerResources(WorkerResources&&) noexcept;
  WorkerResources& operator=(WorkerResources&&) noexcept;
};

/// Makes a planner for one worker thread.
using PlannerFactory = std::function<std::unique_ptr<Planner>(
    const PlannerSpec& spec, const PlannerConfig& config, WorkerResources& worker)>;

/// The built-in planners: fmp-N (policy sampling + best-of-N), OMPL planners, expert.
std::unique_ptr<Planner> makeBuiltinPlanner(const PlannerSpec& spec, const PlannerConfig& config,
                                            WorkerResources& worker);

}  // namespace fmp::evaluator
