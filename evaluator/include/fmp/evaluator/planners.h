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
  /// "fmp-100", "fmp-100@fs5" (flow steps other than 20), "dmp-100@ds10" (10 DDIM steps),
  /// "gmm-100", "det-1", "fmp-1@ns0.5" (noise scale other
  /// than 1), "fmp-100@truncated" (no goal
  /// completion), "fmp-100+min-cost", "fmp-100+guide",
  /// "fmp-100+opt", "fmp-100+guide+opt", "rrtc", "rrtc@bullet" (the Bullet hot-loop checker
  /// instead of the default spheres), ...
  std::string label() const;
};

/// Goal completion: appends to `path` the joint-space segment from its last waypoint to `goal`,
/// interpolated at `max_step_rad`, when Bullet (`judge`) finds it free at `resolution_rad`.
/// Returns "joined", "segment_in_collision" (path unchanged) or "at_goal" (nothing to add).
std::string completeToGoal(CollisionWorld& judge, JointPath& path, const Eigen::VectorXd& goal,
                           double max_step_rad, double resolution_rad);

/// Parses "fmp-N", "fmp" (N = 1), either with "+guide" and/or "+opt", "dmp-N", "gmm-N" (with
/// "+opt"), "det-1", "expert" or an OMPL planner name; throws fmp::Error naming the text and
/// the choices otherwise.
PlannerSpec parsePlannerSpec(const std::string& text);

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

/// The settings of `spec` that determine its results, as JSON (hashed into eval_runs.config_hash).
nlohmann::json plannerSettingsJson(const PlannerSpec& spec, const PlannerConfig& config);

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
