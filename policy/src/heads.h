// The policy's heads (the paper's ablations): the formulations (flow matching, DDPM diffusion,
// a Gaussian mixture, deterministic regression) as tensor functions any network can use, and the
// chunk networks of the flow and diffusion heads (1-D U-Net, transformer decoder, DiT). Internal
// to policy/: only policy sources include Torch.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

#include "fmp/policy/train.h"

namespace fmp::policy {

enum class Head { Flow, Diffusion, Gmm, Regression };
enum class HeadArch { Mlp, Unet, Transformer, Dit };
Head headOf(const ModelConfig& config);
HeadArch headArchOf(const ModelConfig& config);
/// True for the heads that integrate from noise (flow and diffusion): they need a time input.
bool iterativeHead(Head head);

/// Sinusoidal features of tau in [0, 1] ([B] or [1]) -> [B, dim] (dim even): sin and cos of
/// 1000 tau at geometric frequencies.
torch::Tensor timeFeatures(const torch::Tensor& tau, int64_t dim);

/// Masked mean of squared differences: what flow matching, diffusion and regression minimise.
torch::Tensor maskedSquaredError(const torch::Tensor& prediction, const torch::Tensor& target,
                                 const torch::Tensor& mask);

// ---------------------------------------------------------------- diffusion (DDPM)
/// The cosine noise schedule of improved DDPM (s = 0.008, beta capped at 0.999) over T steps.
/// Index t = 1..T; alpha_bar[0] = 1 (clean data).
struct DiffusionSchedule {
  explicit DiffusionSchedule(int steps);
  int steps;
  std::vector<double> alpha_bar;  ///< [T + 1]
  double beta(int t) const {
    return 1.0 - alpha_bar[static_cast<size_t>(t)] / alpha_bar[static_cast<size_t>(t - 1)];
  }
};

/// A training sample's step t = 1 + floor(u T) for u ~ U[0, 1) ([B] integer tensor), so the
/// trainer's tau draws pick the steps.
torch::Tensor diffusionStepOf(const torch::Tensor& u, const DiffusionSchedule& schedule);
/// x_t = sqrt(alpha_bar_t) x0 + sqrt(1 - alpha_bar_t) eps for steps t [B].
torch::Tensor diffusionNoised(const torch::Tensor& x0, const torch::Tensor& eps,
                              const torch::Tensor& t, const DiffusionSchedule& schedule);
/// The network's time input for step t: t / T.
torch::Tensor diffusionTau(const torch::Tensor& t, const DiffusionSchedule& schedule);

/// DDPM and DDIM clip the clean chunk they predict at each step to +-this, in units of the
/// training data's standard deviation (the heads learn normalised increments).
constexpr double kCleanChunkClip = 5.0;

/// eps(x, tau) of the denoiser; tau is [1].
using DenoiseFn = std::function<torch::Tensor(const torch::Tensor& x, const torch::Tensor& tau)>;
/// Samples from x = x_T: with steps == T, DDPM ancestral sampling (noise z from `gen` each
/// step); with fewer, deterministic DDIM (eta = 0) on `steps` evenly spaced steps. Throws
/// fmp::Error when steps is < 1 or > T. `stop` (optional) is asked before each step; true
/// returns an undefined tensor. Both clip their clean-chunk estimate to +-kCleanChunkClip.
torch::Tensor diffusionSample(const DenoiseFn& eps, torch::Tensor x,
                              const DiffusionSchedule& schedule, int steps, at::Generator gen,
                              const std::function<bool()>& stop = nullptr);

// ---------------------------------------------------------------- Gaussian mixture
/// Outputs of a K-component diagonal mixture over D entries: K logits, K x D means, K x D
/// log standard deviations.
int64_t gmmOutputs(int64_t components, int64_t dims);
/// Negative log-likelihood of x0 [B, D] under the mixture `raw` [B, gmmOutputs(K, D)], over the
/// entries where mask is 1, divided by the mask's sum (per entry, like the other losses).
torch::Tensor gmmLoss(const torch::Tensor& raw, const torch::Tensor& x0, const torch::Tensor& mask,
                      int64_t components);
/// One sample per row: a component drawn by its weight, then its mean plus `noise_scale`
/// times its standard deviation times a standard normal draw (all from `gen`).
torch::Tensor gmmSample(const torch::Tensor& raw, int64_t components, at::Generator gen,
                        double noise_scale);

// ---------------------------------------------------------------- chunk networks
/// What a chunk network computes once per policy call and reuses at every sampling step.
struct HeadState {
  torch::Tensor cond;                 ///< per-candidate condition ([B, width] of the network)
  std::vector<torch::Tensor> memory;  ///< transformer: each block's cross-attention keys and values
};

/// A network over a chunk x [B, H*dof] given the time embedding [B or 1, d] and the condition
/// (flow velocity or diffusion epsilon), with the architecture of `head_arch`.
struct ChunkNet : torch::nn::Module {
  /// cond [B, 3d] (encoder summary), tokens [B, L, d] (encoder output).
  virtual HeadState prepare(const torch::Tensor& cond, const torch::Tensor& tokens) = 0;
  virtual torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb,
                                const HeadState& state) = 0;
};

/// The U-Net, transformer or DiT network of `config` (not the MLP: FlowNet keeps FMP's own).
std::shared_ptr<ChunkNet> makeChunkNet(const ModelConfig& config);

}  // namespace fmp::policy
