// The Flow Motion Policy network (paper "Network Architecture") in LibTorch. Internal to
// policy/: only policy sources include Torch.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "data.h"
#include "fmp/policy/train.h"
#include "heads.h"
#include "point_sets.h"

namespace fmp::policy {

/// Gathers rows of x [B, N, C] by idx: [M] (shared by the batch) or [B, M...] -> [B, M..., C].
torch::Tensor gatherRows(const torch::Tensor& x, const torch::Tensor& idx);

/// PointNet++ set abstraction: group neighbours around the centres (indices precomputed by
/// farthest point sampling and ball query), shared MLP on (relative xyz / radius, features),
/// max-pool over each group.
struct SetAbstractionImpl : torch::nn::Module {
  SetAbstractionImpl(int in_features, const std::vector<int>& widths, double radius);
  /// points [B,N,3], features [B,N,C] (undefined for none), centres [K] or [B,K], groups
  /// [K,k] or [B,K,k] -> (centre xyz [B,K,3], features [B,K,widths.back()]).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& points,
                                                  const torch::Tensor& features,
                                                  const torch::Tensor& centres,
                                                  const torch::Tensor& groups);
  torch::nn::Sequential mlp{nullptr};
  double radius;
};
TORCH_MODULE(SetAbstraction);

/// Two set-abstraction layers, projected to d_model tokens with a learned xyz embedding.
struct CloudEncoderImpl : torch::nn::Module {
  CloudEncoderImpl(const std::vector<int>& sa1, const std::vector<int>& sa2, double r1, double r2,
                   int d_model);
  /// -> tokens [B, K2, d_model]
  torch::Tensor forward(const torch::Tensor& points, const torch::Tensor& c1,
                        const torch::Tensor& g1, const torch::Tensor& c2, const torch::Tensor& g2);
  SetAbstraction sa1{nullptr}, sa2{nullptr};
  torch::nn::Linear proj{nullptr}, pos{nullptr};
};
TORCH_MODULE(CloudEncoder);

/// softmax(q k^T / sqrt(dh)) v over [n, lq, dh] queries and [n, lk, dh] keys and values (CPU
/// float32: Eigen kernels with an exact hand-written backward; elsewhere plain matmuls).
torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v);

/// Pre-norm transformer encoder block.
struct EncoderBlockImpl : torch::nn::Module {
  EncoderBlockImpl(int d_model, int heads, int ff);
  torch::Tensor forward(const torch::Tensor& x);
  int heads;
  torch::nn::LayerNorm ln1{nullptr}, ln2{nullptr};
  torch::nn::Linear qkv{nullptr}, out{nullptr}, ff1{nullptr}, ff2{nullptr};
};
TORCH_MODULE(EncoderBlock);

/// Index tensors of one or more clouds for CloudEncoder.
struct CloudIndex {
  torch::Tensor c1, g1, c2, g2;
};

/// The encoder's output for a batch of observations.
struct Encoded {
  torch::Tensor tokens;  ///< [B, L, d] after the final LayerNorm (L = 2 + K_r + K_w)
  torch::Tensor cond;    ///< [B, 3d]: out(q_t), out(goal), mean(out)
};

struct FlowNetImpl : torch::nn::Module {
  explicit FlowNetImpl(const ModelConfig& config);

  /// Scene clouds [S, Nw, 3] -> scene tokens [S, Kw, d] (encoded once per problem).
  torch::Tensor encodeScene(const torch::Tensor& points, const CloudIndex& index);
  /// Observation -> encoder tokens and condition: normalised q_t and q_goal [B, dof], robot
  /// cloud [B, Nr, 3] (with the shared robot index), scene tokens [B, Kw, d].
  Encoded encode(const torch::Tensor& q, const torch::Tensor& goal,
                 const torch::Tensor& robot_points, const CloudIndex& robot_index,
                 const torch::Tensor& scene_tokens);
  /// What the head computes once per policy call and every sampling step reuses (the MLP: the
  /// condition's share of its first layer).
  HeadState prepareHead(const Encoded& encoded);
  /// Flow and diffusion heads: the network at x [B, H*dof], tau [B] or [1] (flow: the
  /// velocity field v(x^tau, tau | O); diffusion: epsilon at step tau T).
  torch::Tensor denoise(const torch::Tensor& x, const torch::Tensor& tau, const HeadState& state);
  /// Gmm and regression heads: the head's output (mixture parameters; the chunk).
  torch::Tensor predict(const HeadState& state);
  /// The head's training loss on target chunks x0 [B, H*dof] (masked where padded); tau [B]
  /// and eps (same shape as x0) are the draws of the iterative heads.
  torch::Tensor loss(const Encoded& encoded, const torch::Tensor& x0, const torch::Tensor& mask,
                     const torch::Tensor& tau, const torch::Tensor& eps);

  ModelConfig config;
  Head head;
  HeadArch arch;
  torch::nn::Sequential q_embed{nullptr};
  CloudEncoder robot_encoder{nullptr}, scene_encoder{nullptr};
  torch::Tensor token_type;  ///< [4, d]: q_t, goal, robot, scene
  torch::nn::ModuleList blocks{nullptr};
  torch::nn::LayerNorm final_ln{nullptr};
  torch::nn::Sequential time_mlp{nullptr};  ///< flow and diffusion
  // The MLP head (FMP's): head_x and head_t only for flow and diffusion.
  torch::nn::Linear head_x{nullptr}, head_t{nullptr}, head_c{nullptr};
  torch::nn::Sequential head_rest{nullptr};
  std::shared_ptr<ChunkNet> chunk_net;          ///< unet, transformer, dit
  std::unique_ptr<DiffusionSchedule> schedule;  ///< diffusion
};
TORCH_MODULE(FlowNet);

int64_t parameterCount(const torch::nn::Module& module);

/// Index tensors of a Grouping (int64, on `device`): shared shapes [K], [K,k].
CloudIndex toIndex(const Grouping& g, const ModelConfig& c, bool scene,
                   const torch::Device& device);
/// Stacks per-cloud indices into batched ones [S,K], [S,K,k].
CloudIndex stackIndex(const std::vector<const CloudIndex*>& parts);

/// Copies every parameter of `from` into `to` (same architecture).
void copyParameters(const torch::nn::Module& from, torch::nn::Module& to);

/// Model file: the network's parameters and a metadata JSON string ("metadata").
void saveModelFile(const std::string& path, FlowNet& net, const nlohmann::json& metadata);
/// A model file read once: its metadata, its content hash (models.file_hash) and the archive
/// its parameters come from.
struct ModelFile {
  std::string path;
  nlohmann::json metadata;
  std::string hash;
  torch::serialize::InputArchive archive;
};
/// Reads a model file (throws fmp::Error naming the file when it is missing or not one).
ModelFile openModelFile(const std::string& path);
/// Content hash of a model file (the models.file_hash column).
std::string modelFileHash(const std::string& path);
/// Loads the parameters of an opened model file into `net`.
void loadModelParameters(ModelFile& file, FlowNet& net);

/// An Eigen vector as a float32 tensor [n] on `device`.
torch::Tensor vectorTensor(const Eigen::VectorXd& v, const torch::Device& device);

/// The normalisation as [dof] tensors on a device (trainer and sampler).
struct NormalizationTensors {
  NormalizationTensors() = default;
  NormalizationTensors(const Normalization& n, const torch::Device& device);
  torch::Tensor q_mean, q_std, dq_mean, dq_std;
};

/// Flow matching (paper Eq. 3-5): the point x^tau = (1 - tau) x0 + tau eps on the straight path
/// from data (tau = 0) to noise (tau = 1); tau is [B] and broadcasts over x's other dims.
torch::Tensor flowInterpolate(const torch::Tensor& x0, const torch::Tensor& eps,
                              const torch::Tensor& tau);
/// || v - (eps - x0) ||^2 averaged over the entries where mask is 1 (padding is not learned).
torch::Tensor flowMatchingLoss(const torch::Tensor& v, const torch::Tensor& x0,
                               const torch::Tensor& eps, const torch::Tensor& mask);
/// What a Torch failure says, without its C++ backtrace (at most 300 characters). Torch throws
/// c10::Error and also torch::jit::ErrorReport, which is not one (a corrupted archive: found by
/// fuzz/model_fuzz), so callers catch std::exception.
std::string torchMessage(const std::exception& e);

/// Euler integration of dx/dtau = v(x, tau) from tau = 1 (x = noise) to tau = 0 in `steps`
/// equal steps (Eq. 6); v gets tau as a [1] tensor. `after`, when set, maps x after step k
/// (0-based) to the x the next step starts from (cost guidance). `stop`, when set, is asked
/// before each step; true ends the integration with an undefined tensor (a caller's deadline).
torch::Tensor eulerSample(
    const std::function<torch::Tensor(const torch::Tensor&, const torch::Tensor&)>& v,
    torch::Tensor x, int steps,
    const std::function<torch::Tensor(const torch::Tensor&, int)>& after = nullptr,
    const std::function<bool()>& stop = nullptr);

/// Stops glibc from unmapping freed tensor memory (page faults dominated sampling otherwise).
void keepAllocatorMemory();

/// Parses and checks a --device value; throws fmp::Error when CUDA is asked for but absent.
torch::Device parseDevice(const std::string& device);

}  // namespace fmp::policy
