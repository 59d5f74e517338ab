// The Flow Motion Policy as the rest of fmp sees it: load a trained model, sample N candidate
// paths for a problem. Torch-free on purpose: LibTorch stays inside policy/src.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/core/deadline.h"
#include "fmp/core/path_metrics.h"
#include "fmp/core/robot_model.h"

namespace fmp::policy {

/// The stage's name, so the CLI can list which stages are built in.
const char* stageName();

/// One planning query: everything in the robot base frame.
struct PolicyQuery {
  Eigen::VectorXd start;                      ///< q_0 (dof)
  Eigen::VectorXd goal;                       ///< q_goal (dof)
  std::vector<Eigen::Vector3f> scene_points;  ///< P_w (any count; resampled to the model's)
};

/// Cost guidance of the flow sampler (fmp-N+guide): after each of the last `steps` Euler steps
/// of every policy call, the chunk's increments move along −weight · ∇C, where C is a cost of
/// the configurations they reach (q_t = q_0 + Σ_{s≤t} Δq_s, so ∂C/∂Δq_s = Σ_{t≥s} ∂C/∂q_t, a
/// reversed cumulative sum). The increments are then held to the training data's step bound.
struct SampleGuidance {
  int steps{0};        ///< k, the last Euler steps guided; 0 = plain FMP
  double weight{0.0};  ///< λ (rad² per unit of cost gradient); 0 = plain FMP, bit for bit
  /// false: steepest descent in the increments (Δq_s −= λ Σ_{t≥s} ∂C/∂q_t; a change of an early
  /// increment moves every later waypoint, so the waypoints move up to H times λ∇). true:
  /// steepest descent in the waypoints (q_t −= λ ∂C/∂q_t, the increments follow as
  /// differences; each waypoint moves by λ times its own gradient).
  bool waypoint_space{true};
  /// C at the configurations `q` (one per row: the N candidates' chunk waypoints, candidate
  /// major) and ∂C/∂q into `grad` (same shape); returns C. Called on the calling thread.
  std::function<double(const Eigen::MatrixXd& q, Eigen::MatrixXd& grad)> cost;
  bool active() const { return steps > 0 && weight != 0.0 && static_cast<bool>(cost); }
};

struct SampleSettings {
  int candidates{100};  ///< N paths in one batched tensor
  int flow_steps{20};   ///< flow head: Euler steps from tau = 1 to 0
  /// Diffusion head: denoising steps; the model's DDPM steps (0 = those) sample DDPM, fewer
  /// deterministic DDIM on evenly spaced steps.
  int denoise_steps{0};
  int rollout_steps{0};  ///< T waypoints after the start; 0 = the model's default
  uint64_t seed{1};      ///< noise seed (independent noise per candidate and per call)
  /// Standard deviation of the initial noise x_1 (the sampling temperature; the gmm head: of
  /// its Gaussian draw; the regression head has none). 1 samples the
  /// trained prior; below 1 draws from nearer the flow's modes, trading diversity for
  /// single-sample quality (0 = one deterministic path per call).
  double noise_scale{1.0};
  SampleGuidance guidance;
  /// A caller's wall-clock stop, looked at before each Euler step of every policy call: past
  /// it, sampling returns at once with Candidates::stopped_at_deadline set.
  Deadline deadline;
  /// Early exit: when set, asked about every new waypoint of a candidate; the first waypoint it
  /// accepts ends that candidate's path, and later policy calls leave the candidate out (the
  /// evaluator passes "reaches the goal pose", where best-of-N truncates the path anyway). Its
  /// noise is drawn all the same, so every other candidate gets the increments it would get
  /// without it. Flow and regression heads; the others (noise drawn inside) ignore it.
  std::function<bool(const Eigen::VectorXd& q)> done;
};

/// Where the time of one sample() call went (seconds).
struct SampleTimes {
  double scene_encode_s{0.0};  ///< scene point cloud -> tokens, once per problem
  double rollout_s{
      0.0};  ///< all policy calls (robot cloud, encoder, flow head steps), guidance included
  double guidance_s{0.0};     ///< of which the guidance steps (cost gradients and updates)
  double robot_cloud_s{0.0};  ///< of which the robot clouds of the N candidates (FK, in C++)
  double encode_s{0.0};       ///< of which the encoder passes (robot clouds, transformer)
  double head_s{0.0};         ///< of which the head's steps (Euler / denoising / one pass)
  double total_s{0.0};
};

struct Candidates {
  std::vector<JointPath> paths;  ///< N paths, each T+1 waypoints starting at the start
  SampleTimes times;
  /// SampleSettings::deadline passed before the last Euler step: `paths` is empty.
  bool stopped_at_deadline{false};
};

/// A trained model loaded for inference. Not thread-safe: one per thread.
class FlowPolicy {
 public:
  /// Loads `model_path` (written by `fmp train`) for `robot` (checked against the model's
  /// joint count); `device` is "cpu" or "cuda". Throws fmp::Error naming the file.
  static std::unique_ptr<FlowPolicy> load(const std::string& model_path, const RobotModel& robot,
                                          const std::string& device = "cpu");
  ~FlowPolicy();
  FlowPolicy(const FlowPolicy&) = delete;
  FlowPolicy& operator=(const FlowPolicy&) = delete;

  Candidates sample(const PolicyQuery& query, const SampleSettings& settings) const;

  int chunkSize() const;  ///< H
  /// The model's head: flow, diffusion, gmm or regression (ModelConfig::head).
  const std::string& head() const;
  int rolloutSteps() const;   ///< default T
  double maxStepRad() const;  ///< the training data's per-joint step bound
  /// The model's metadata as stored in the `models` table: name, config, normalization,
  /// stats (loss curves), dataset_hash, file_hash.
  const nlohmann::json& metadata() const;

  struct Impl;

 private:
  explicit FlowPolicy(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The metadata of a model file without loading its network (no robot needed), plus its
/// "file_hash". Throws fmp::Error naming the file when it is missing or not a model file.
nlohmann::json readModelMetadata(const std::string& model_path);

/// Threads for the policy's matrix products (OpenBLAS); Torch's own intra-op pool is kept at
/// one thread, since both pools together oversubscribe small machines. 0 = all cores.
void setTorchThreads(int threads);

}  // namespace fmp::policy
