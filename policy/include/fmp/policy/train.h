// Training the Flow Motion Policy from a dataset database (Torch-free interface).
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp::policy {

/// Architecture settings; saved with the model. Defaults: 1.25 M parameters, sized so that
/// N = 100 candidates x T = 64 steps x 20 Euler steps fit the CPU budget: the encoder sees
/// 2 + K_r + K_w = 26 tokens per candidate per call, the head runs 20 times per call.
struct ModelConfig {
  int dof{6};
  /// H: joint increments predicted per policy call. With T = 64 a rollout is 4 calls: fewer
  /// calls mean fewer encoder passes over N candidates (the policy's cost on a CPU).
  int chunk{16};
  /// T: waypoints a rollout adds after the start. Default: the training trajectories' step
  /// count rounded up to a multiple of H, so one rollout covers a whole expert trajectory
  /// (the expert writes 64 waypoints = 63 steps -> T = 64).
  int rollout{64};
  int d_model{128};
  int heads{4};
  int layers{4};
  int ff{256};
  // Robot cloud P_r: points pre-sampled on the link surfaces, moved by FK.
  // It runs for every candidate at every policy call, so it is kept light.
  int robot_points{256};
  int robot_sa1_centers{32};
  int robot_sa1_k{8};
  double robot_sa1_radius{0.10};
  int robot_tokens{8};  ///< K_r, second set-abstraction layer
  int robot_sa2_k{8};
  double robot_sa2_radius{0.25};
  // Scene cloud P_w.
  int scene_points{2048};
  int scene_sa1_centers{256};
  int scene_sa1_k{32};
  double scene_sa1_radius{0.10};
  int scene_tokens{16};  ///< K_w
  int scene_sa2_k{32};
  double scene_sa2_radius{0.40};
  // Head (the paper's ablations, Table II / Fig. 3): what it learns and what network does it.
  /// flow (flow matching, Euler sampling: FMP), diffusion (DDPM epsilon-prediction: DMP), gmm
  /// (a K-component Gaussian mixture over the chunk, Neural MP style) or regression (one
  /// deterministic chunk, L2: a PerFACT-style baseline).
  std::string head{"flow"};
  /// The flow/diffusion network over (x, tau, condition): mlp (FMP's), unet (1-D temporal
  /// U-Net over the chunk with FiLM), transformer (decoder over the chunk's tokens
  /// cross-attending to the encoder's tokens) or dit (DiT blocks with adaLN-Zero). gmm and
  /// regression use the MLP.
  std::string head_arch{"mlp"};
  int head_hidden{384};
  int head_layers{2};  ///< MLP layers; blocks of the transformer and DiT heads
  int time_embed{64};
  int gmm_components{8};     ///< K of the gmm head
  int diffusion_steps{100};  ///< DDPM steps of the diffusion head (its training schedule)
  int unet_channels{64};     ///< the U-Net's first level width (doubled at the second)

  nlohmann::json toJson() const;
  /// Reads a config; unknown keys are errors naming `where` and the key.
  static ModelConfig fromJson(const nlohmann::json& json, const std::string& where);
  /// Throws fmp::Error naming the field when a value is out of range.
  void validate() const;
};

/// The heads and head architectures ModelConfig accepts.
const std::vector<std::string>& headNames();
const std::vector<std::string>& headArchNames();

/// Everything `fmp train` takes.
struct TrainSettings {
  std::string db_path;
  std::string out_path;       ///< model file; the checkpoint is `<out>.ckpt`
  std::string name;           ///< models.name; default: the file's stem
  std::string device{"cpu"};  ///< cpu | cuda
  int steps{2000};
  int batch{64};
  int scenes_per_batch{4};  ///< a batch draws its samples from this many scenes
  double lr{5e-4};
  double weight_decay{0.01};
  double warmup_fraction{0.05};  ///< linear warm-up over this share of the steps
  double min_lr_ratio{0.1};      ///< cosine decays to lr * this
  double grad_clip{1.0};
  double ema{0.0};    ///< EMA decay of the weights (0 = off); the file gets EMA weights
  int eval_every{0};  ///< steps between validation passes; 0 = once per epoch
  int checkpoint_every{500};
  int val_samples{512};      ///< fixed validation samples (fixed tau and noise)
  double val_fraction{0.1};  ///< scenes held out when the database has no `val` split
  int max_trajectories{0};   ///< use at most this many training trajectories (0 = all)
  int log_every{50};
  int threads{0};  ///< matrix-product threads (setTorchThreads); 0 = all cores
  uint64_t seed{1};
  bool resume{true};        ///< continue from `<out>.ckpt` when it exists
  int stop_after{0};        ///< stop (checkpointed) after this many steps in this run; 0 = never
  bool auto_rollout{true};  ///< set model.rollout from the data (see ModelConfig::rollout)
  /// "none", or "yaw": each batch scene turns about the base z axis by a random angle and the
  /// base joint by the same (exact for robots that pass policy::yawSymmetry; refused otherwise).
  std::string augment{"none"};
  ModelConfig model;
  /// Held-out check during training: every `probe_every` steps (and at the end) the current
  /// weights (EMA when on) are written to `<out>.probe.pt` and `probe(file, step)` is called; its
  /// JSON (e.g. success rates on a small fixed suite) goes into the curve entry of that step
  /// ("probe"; with EMA on, the raw weights' go into "probe_raw") and so into the model file.
  /// Not part of the training result (not in toJson).
  std::function<nlohmann::json(const std::string& model_file, int step)> probe;
  int probe_every{0};

  /// The one list of the settings that define the training result (everything but paths,
  /// logging, threads, resume, stop_after and the probe; the model config is its own list):
  /// toJson, fromJson and the resume check walk it (fmp/core/settings_fields.h).
  template <class Self, class Visit>
  static void fields(Self& s, Visit&& visit) {
    visit("/steps", s.steps);
    visit("/batch", s.batch);
    visit("/scenes_per_batch", s.scenes_per_batch);
    visit("/lr", s.lr);
    visit("/weight_decay", s.weight_decay);
    visit("/warmup_fraction", s.warmup_fraction);
    visit("/min_lr_ratio", s.min_lr_ratio);
    visit("/grad_clip", s.grad_clip);
    visit("/ema", s.ema);
    visit("/eval_every", s.eval_every);
    visit("/val_samples", s.val_samples);
    visit("/val_fraction", s.val_fraction);
    visit("/max_trajectories", s.max_trajectories);
    visit("/seed", s.seed);
    visit("/augment", s.augment);
    visit("/auto_rollout", s.auto_rollout);
  }
  /// The listed fields, the model config ("model") and the fixed optimiser and schedule names;
  /// stored in the model file and its checkpoint.
  nlohmann::json toJson() const;
  /// Reads what toJson writes; a field it lacks keeps its default. Throws fmp::Error naming
  /// `where` and the field.
  static TrainSettings fromJson(const nlohmann::json& json, const std::string& where);
  /// Why a checkpoint whose stored settings are `stored` cannot be resumed with these settings
  /// (the first field that differs, a field added since counting as its default); nothing when
  /// it can.
  std::optional<std::string> resumeMismatch(const nlohmann::json& stored) const;
};

struct TrainResult {
  int64_t model_id{0};  ///< row in the dataset's `models` table
  int64_t run_id{0};
  int64_t parameters{0};
  int steps_done{0};     ///< total steps of the model (including resumed ones)
  bool finished{false};  ///< false when stopped early by stop_after
  double last_train_loss{0.0};
  double last_val_loss{0.0};
  double samples_per_s{0.0};        ///< training samples per second of this call (probes excluded)
  double data_share{0.0};           ///< share of that time spent assembling batches
  nlohmann::json curve;             ///< [{step, train_loss, val_loss, lr, elapsed_s}]
  std::vector<double> step_losses;  ///< loss of every step run in this call
};

/// Trains (or resumes) a model; writes the model file, and a `models` row in the dataset.
TrainResult trainPolicy(const TrainSettings& settings, const RobotModel& robot);

/// Writes an untrained model file (seeded random weights, normalisation of increments with
/// std `step_std`) for `robot`: for timing architectures (bench/policy_bench) without data.
void writeUntrainedModel(const ModelConfig& config, const RobotModel& robot,
                         const std::string& path, uint64_t seed = 1, double step_std = 0.03);

/// Parameter count of a model with this config (builds it).
int64_t countParameters(const ModelConfig& config);

}  // namespace fmp::policy
