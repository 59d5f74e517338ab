// The policy's heads: formulations as tensor functions and the chunk networks (see heads.h).
#include "heads.h"

#include <cmath>

#include "fmp/core/error.h"
#include "model.h"

namespace fmp::policy {

namespace nn = torch::nn;

Head headOf(const ModelConfig& c) {
  if (c.head == "flow") return Head::Flow;
  if (c.head == "diffusion") return Head::Diffusion;
  if (c.head == "gmm") return Head::Gmm;
  if (c.head == "regression") return Head::Regression;
  throw Error("model config: unknown head '" + c.head + "'");
}

HeadArch headArchOf(const ModelConfig& c) {
  if (c.head_arch == "mlp") return HeadArch::Mlp;
  if (c.head_arch == "unet") return HeadArch::Unet;
  if (c.head_arch == "transformer") return HeadArch::Transformer;
  if (c.head_arch == "dit") return HeadArch::Dit;
  throw Error("model config: unknown head_arch '" + c.head_arch + "'");
}

bool iterativeHead(Head head) { return head == Head::Flow || head == Head::Diffusion; }

torch::Tensor timeFeatures(const torch::Tensor& tau, int64_t dim) {
  const int64_t half = dim / 2;
  const torch::Tensor freqs = torch::exp(torch::arange(half, tau.options()) *
                                         (-std::log(10000.0) / static_cast<double>(half)));
  const torch::Tensor args = tau.unsqueeze(-1) * 1000.0 * freqs.unsqueeze(0);
  return torch::cat({torch::sin(args), torch::cos(args)}, -1);
}

torch::Tensor maskedSquaredError(const torch::Tensor& prediction, const torch::Tensor& target,
                                 const torch::Tensor& mask) {
  return ((prediction - target).square() * mask).sum() / mask.sum().clamp_min(1.0);
}

// ---------------------------------------------------------------- diffusion

DiffusionSchedule::DiffusionSchedule(int t) : steps(t) {
  if (t < 1) throw Error("diffusion: the schedule needs at least 1 step, got " + std::to_string(t));
  const double s = 0.008;
  auto f = [&](double u) { return std::pow(std::cos((u + s) / (1.0 + s) * M_PI / 2.0), 2.0); };
  alpha_bar.assign(static_cast<size_t>(t) + 1, 1.0);
  for (int i = 1; i <= t; ++i) {
    const double beta =
        std::min(1.0 - f(static_cast<double>(i) / t) / f(static_cast<double>(i - 1) / t), 0.999);
    alpha_bar[static_cast<size_t>(i)] = alpha_bar[static_cast<size_t>(i - 1)] * (1.0 - beta);
  }
}

namespace {

torch::Tensor scheduleTensor(const DiffusionSchedule& s, const torch::TensorOptions& options) {
  std::vector<float> v(s.alpha_bar.begin(), s.alpha_bar.end());
  return torch::from_blob(v.data(), {static_cast<int64_t>(v.size())}, torch::kFloat32)
      .clone()
      .to(options.device());
}

/// v [B] as [B, 1, ...] to broadcast over x's other dimensions.
torch::Tensor perRow(const torch::Tensor& v, const torch::Tensor& x) {
  std::vector<int64_t> shape(static_cast<size_t>(x.dim()), 1);
  shape[0] = v.size(0);
  return v.view(shape);
}

}  // namespace

torch::Tensor diffusionStepOf(const torch::Tensor& u, const DiffusionSchedule& s) {
  return (u * s.steps).floor().to(torch::kInt64).clamp(0, s.steps - 1) + 1;
}

torch::Tensor diffusionNoised(const torch::Tensor& x0, const torch::Tensor& eps,
                              const torch::Tensor& t, const DiffusionSchedule& s) {
  const torch::Tensor ab = scheduleTensor(s, x0.options()).index_select(0, t.to(x0.device()));
  return perRow(ab.sqrt(), x0) * x0 + perRow((1.0 - ab).sqrt(), x0) * eps;
}

torch::Tensor diffusionTau(const torch::Tensor& t, const DiffusionSchedule& s) {
  return t.to(torch::kFloat32) / static_cast<double>(s.steps);
}

torch::Tensor diffusionSample(const DenoiseFn& eps_fn, torch::Tensor x, const DiffusionSchedule& s,
                              int steps, at::Generator gen, const std::function<bool()>& stop) {
  if (steps < 1 || steps > s.steps)
    throw Error("diffusion sampler: denoising steps must be 1.." + std::to_string(s.steps) +
                " (the model's DDPM steps), got " + std::to_string(steps));
  const auto tau = [&](int t) {
    return torch::full({1}, static_cast<double>(t) / s.steps, x.options());
  };
  // The clean chunk step t implies, clipped (as diffusers' clip_sample): at t = T the cosine
  // schedule leaves sqrt(alpha_bar) ~ 5e-4, which multiplies any error of eps.
  const auto cleanChunk = [](const torch::Tensor& xt, const torch::Tensor& e, double ab) {
    return ((xt - std::sqrt(1.0 - ab) * e) / std::sqrt(ab))
        .clamp(-kCleanChunkClip, kCleanChunkClip);
  };
  if (steps == s.steps) {
    // DDPM ancestral sampling through the clean chunk (as diffusers with clip_sample): x0 =
    // (x_t - sqrt(1 - abar_t) eps) / sqrt(abar_t), clipped to +-kCleanChunkClip, then the posterior
    // mean sqrt(abar_{t-1}) beta_t / (1 - abar_t) x0 + sqrt(alpha_t) (1 - abar_{t-1}) /
    // (1 - abar_t) x_t plus sigma_t z. Unclipped this is the textbook step (x_t - beta_t /
    // sqrt(1 - abar_t) eps) / sqrt(alpha_t), which at t = T divides eps's error by sqrt(1 -
    // 0.999): trained models' paths blew up (0 % on the ablation suite; the toy's eps is exact).
    for (int t = s.steps; t >= 1; --t) {
      if (stop && stop()) return torch::Tensor();
      const double ab = s.alpha_bar[static_cast<size_t>(t)],
                   ab_prev = s.alpha_bar[static_cast<size_t>(t - 1)];
      const double beta = s.beta(t);
      const torch::Tensor e = eps_fn(x, tau(t));
      const torch::Tensor x0 = cleanChunk(x, e, ab);
      x = (std::sqrt(ab_prev) * beta / (1.0 - ab)) * x0 +
          (std::sqrt(1.0 - beta) * (1.0 - ab_prev) / (1.0 - ab)) * x;
      if (t > 1) {
        const double sigma = std::sqrt(beta * (1.0 - ab_prev) / (1.0 - ab));
        x = x + sigma * torch::randn(x.sizes(), gen).to(x.device());
      }
    }
    return x;
  }
  // DDIM (eta = 0) on `steps` of the T steps, evenly spaced from t = 1 ("leading" spacing, as
  // diffusers): with steps = 20 of 100, t = 96, 91, ..., 1. The noise stands for x_96, whose
  // sqrt(alpha_bar) = 0.06 is small, where t = T's (5e-4) would amplify eps's error 2000-fold.
  std::vector<int> ts;
  for (int i = steps - 1; i >= 0; --i) ts.push_back(i * (s.steps / steps) + 1);
  for (size_t i = 0; i < ts.size(); ++i) {
    if (stop && stop()) return torch::Tensor();
    const int t = ts[i], t_prev = i + 1 < ts.size() ? ts[i + 1] : 0;
    const double ab = s.alpha_bar[static_cast<size_t>(t)],
                 ab_prev = s.alpha_bar[static_cast<size_t>(t_prev)];
    const torch::Tensor e = eps_fn(x, tau(t));
    const torch::Tensor x0 = cleanChunk(x, e, ab);
    x = std::sqrt(ab_prev) * x0 + std::sqrt(1.0 - ab_prev) * e;
  }
  return x;
}

// ---------------------------------------------------------------- Gaussian mixture

int64_t gmmOutputs(int64_t k, int64_t d) { return k * (1 + 2 * d); }

namespace {

struct Mixture {
  torch::Tensor log_weights, mean, log_std;  // [B,K], [B,K,D], [B,K,D]
};

Mixture mixtureOf(const torch::Tensor& raw, int64_t k) {
  const int64_t b = raw.size(0), d = (raw.size(1) / k - 1) / 2;
  if (raw.size(1) != gmmOutputs(k, d))
    throw Error("gmm: head output " + std::to_string(raw.size(1)) +
                " does not fit K = " + std::to_string(k));
  Mixture m;
  m.log_weights = torch::log_softmax(raw.narrow(1, 0, k), -1);
  m.mean = raw.narrow(1, k, k * d).view({b, k, d});
  // Bounded log std: the mixture cannot shrink a component onto one sample.
  m.log_std = raw.narrow(1, k + k * d, k * d).view({b, k, d}).clamp(-7.0, 2.0);
  return m;
}

}  // namespace

torch::Tensor gmmLoss(const torch::Tensor& raw, const torch::Tensor& x0, const torch::Tensor& mask,
                      int64_t k) {
  const Mixture m = mixtureOf(raw, k);
  const torch::Tensor z = (x0.unsqueeze(1) - m.mean) * torch::exp(-m.log_std);
  const torch::Tensor log_n =
      (-0.5 * z.square() - m.log_std - 0.5 * std::log(2.0 * M_PI)) * mask.unsqueeze(1);
  const torch::Tensor log_p = torch::logsumexp(m.log_weights + log_n.sum(-1), -1);  // [B]
  return -log_p.sum() / mask.sum().clamp_min(1.0);
}

torch::Tensor gmmSample(const torch::Tensor& raw, int64_t k, at::Generator gen,
                        double noise_scale) {
  const Mixture m = mixtureOf(raw, k);
  const int64_t b = raw.size(0), d = m.mean.size(2);
  const torch::Tensor pick = torch::multinomial(m.log_weights.exp().to(torch::kCPU), 1, true, gen)
                                 .to(raw.device());  // [B,1]
  const torch::Tensor idx = pick.view({b, 1, 1}).expand({b, 1, d});
  const torch::Tensor mean = m.mean.gather(1, idx).squeeze(1),
                      log_std = m.log_std.gather(1, idx).squeeze(1);
  torch::Tensor z = torch::randn({b, d}, gen).to(raw.device());
  return mean + noise_scale * log_std.exp() * z;
}

// ---------------------------------------------------------------- chunk networks

namespace {

/// Multi-head attention of queries [B, Lq, d] over keys and values [B, Lk, d].
torch::Tensor multiHead(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                        int64_t heads) {
  const int64_t b = q.size(0), lq = q.size(1), lk = k.size(1), d = q.size(2), dh = d / heads;
  auto split = [&](const torch::Tensor& x, int64_t l) {
    return x.view({b, l, heads, dh}).transpose(1, 2).reshape({b * heads, l, dh});
  };
  return attention(split(q, lq), split(k, lk), split(v, lk))
      .view({b, heads, lq, dh})
      .transpose(1, 2)
      .reshape({b, lq, d});
}

/// x [B, H*dof] as chunk tokens [B, H, d]: a linear map of each step's increments plus a
/// learned position embedding.
struct ChunkTokensImpl : nn::Module {
  ChunkTokensImpl(int dof, int chunk, int d) : dof(dof), chunk(chunk) {
    in = register_module("proj_in", nn::Linear(dof, d));
    pos = register_parameter("pos", torch::randn({chunk, d}) * 0.02);
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return in->forward(x.view({x.size(0), chunk, dof})) + pos;
  }
  int dof, chunk;
  nn::Linear in{nullptr};
  torch::Tensor pos;
};
TORCH_MODULE(ChunkTokens);

// ---- 1-D temporal U-Net with FiLM (Diffusion Policy's ConditionalUnet1D, two levels).

/// conv -> GroupNorm -> SiLU, FiLM (scale, shift from the embedding), conv -> GroupNorm ->
/// SiLU, plus the (1x1-projected) input.
struct FilmBlockImpl : nn::Module {
  FilmBlockImpl(int in_ch, int out_ch, int emb) {
    conv1 = register_module("conv1", nn::Conv1d(nn::Conv1dOptions(in_ch, out_ch, 3).padding(1)));
    conv2 = register_module("conv2", nn::Conv1d(nn::Conv1dOptions(out_ch, out_ch, 3).padding(1)));
    norm1 = register_module("norm1", nn::GroupNorm(8, out_ch));
    norm2 = register_module("norm2", nn::GroupNorm(8, out_ch));
    film = register_module("film", nn::Linear(emb, 2 * out_ch));
    if (in_ch != out_ch)
      skip = register_module("skip", nn::Conv1d(nn::Conv1dOptions(in_ch, out_ch, 1)));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& emb) {
    torch::Tensor h = torch::silu(norm1->forward(conv1->forward(x)));
    const auto sb = film->forward(emb).unsqueeze(-1).chunk(2, 1);  // [B, C, 1] each
    h = h * (1 + sb[0]) + sb[1];
    h = torch::silu(norm2->forward(conv2->forward(h)));
    return h + (skip ? skip->forward(x) : x);
  }
  nn::Conv1d conv1{nullptr}, conv2{nullptr}, skip{nullptr};
  nn::GroupNorm norm1{nullptr}, norm2{nullptr};
  nn::Linear film{nullptr};
};
TORCH_MODULE(FilmBlock);

struct UnetNet : ChunkNet {
  explicit UnetNet(const ModelConfig& c) : dof(c.dof), chunk(c.chunk) {
    const int d = c.d_model, c1 = c.unet_channels, c2 = 2 * c.unet_channels;
    cond_proj = register_module("cond_proj", nn::Linear(3 * d, d));
    down = register_module("down", FilmBlock(dof, c1, d));
    downsample = register_module("downsample",
                                 nn::Conv1d(nn::Conv1dOptions(c1, c1, 3).stride(2).padding(1)));
    mid1 = register_module("mid1", FilmBlock(c1, c2, d));
    mid2 = register_module("mid2", FilmBlock(c2, c2, d));
    upsample = register_module(
        "upsample",
        nn::ConvTranspose1d(nn::ConvTranspose1dOptions(c2, c2, 4).stride(2).padding(1)));
    up = register_module("up", FilmBlock(c2 + c1, c1, d));
    out = register_module("out", nn::Conv1d(nn::Conv1dOptions(c1, dof, 1)));
  }
  HeadState prepare(const torch::Tensor& cond, const torch::Tensor&) override {
    return {cond_proj->forward(cond), {}};
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb,
                        const HeadState& s) override {
    const int64_t b = x.size(0);
    const torch::Tensor emb = torch::silu(temb + s.cond);
    const torch::Tensor h0 = x.view({b, chunk, dof}).transpose(1, 2);  // [B, dof, H]
    const torch::Tensor h1 = down->forward(h0, emb);                   // [B, c1, H]
    torch::Tensor h =
        mid2->forward(mid1->forward(downsample->forward(h1), emb), emb);  // [B, c2, H/2]
    h = up->forward(torch::cat({upsample->forward(h), h1}, 1), emb);      // [B, c1, H]
    return out->forward(h).transpose(1, 2).reshape({b, chunk * dof});
  }
  int dof, chunk;
  nn::Linear cond_proj{nullptr};
  FilmBlock down{nullptr}, mid1{nullptr}, mid2{nullptr}, up{nullptr};
  nn::Conv1d downsample{nullptr}, out{nullptr};
  nn::ConvTranspose1d upsample{nullptr};
};

// ---- Transformer decoder: chunk tokens self-attend, then cross-attend to the encoder tokens.

struct DecoderBlockImpl : nn::Module {
  DecoderBlockImpl(int d, int heads, int ff) : heads(heads) {
    ln1 = register_module("ln1", nn::LayerNorm(nn::LayerNormOptions({d})));
    ln2 = register_module("ln2", nn::LayerNorm(nn::LayerNormOptions({d})));
    ln3 = register_module("ln3", nn::LayerNorm(nn::LayerNormOptions({d})));
    qkv = register_module("qkv", nn::Linear(d, 3 * d));
    self_out = register_module("self_out", nn::Linear(d, d));
    cross_q = register_module("cross_q", nn::Linear(d, d));
    cross_kv = register_module("cross_kv", nn::Linear(d, 2 * d));
    cross_out = register_module("cross_out", nn::Linear(d, d));
    ff1 = register_module("ff1", nn::Linear(d, ff));
    ff2 = register_module("ff2", nn::Linear(ff, d));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& memory_kv) {
    const auto p = qkv->forward(ln1->forward(x)).chunk(3, -1);
    torch::Tensor y = x + self_out->forward(multiHead(p[0], p[1], p[2], heads));
    const auto kv = memory_kv.chunk(2, -1);
    y = y + cross_out->forward(multiHead(cross_q->forward(ln2->forward(y)), kv[0], kv[1], heads));
    return y + ff2->forward(torch::gelu(ff1->forward(ln3->forward(y)), "tanh"));
  }
  int heads;
  nn::LayerNorm ln1{nullptr}, ln2{nullptr}, ln3{nullptr};
  nn::Linear qkv{nullptr}, self_out{nullptr}, cross_q{nullptr}, cross_kv{nullptr},
      cross_out{nullptr}, ff1{nullptr}, ff2{nullptr};
};
TORCH_MODULE(DecoderBlock);

struct TransformerNet : ChunkNet {
  explicit TransformerNet(const ModelConfig& c) {
    const int d = c.d_model;
    tokens = register_module("tokens", ChunkTokens(c.dof, c.chunk, d));
    blocks = register_module("blocks", nn::ModuleList());
    for (int i = 0; i < c.head_layers; ++i) blocks->push_back(DecoderBlock(d, c.heads, c.ff));
    final_ln = register_module("final_ln", nn::LayerNorm(nn::LayerNormOptions({d})));
    out = register_module("out", nn::Linear(d, c.dof));
  }
  HeadState prepare(const torch::Tensor& cond, const torch::Tensor& memory) override {
    // The encoder tokens' keys and values, once per policy call for every step.
    HeadState s{cond, {}};
    for (const auto& block : *blocks)
      s.memory.push_back(block->as<DecoderBlock>()->cross_kv->forward(memory));
    return s;
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb,
                        const HeadState& s) override {
    torch::Tensor h = tokens->forward(x) + temb.unsqueeze(1);
    size_t i = 0;
    for (const auto& block : *blocks) h = block->as<DecoderBlock>()->forward(h, s.memory[i++]);
    return out->forward(final_ln->forward(h)).reshape({x.size(0), -1});
  }
  ChunkTokens tokens{nullptr};
  nn::ModuleList blocks{nullptr};
  nn::LayerNorm final_ln{nullptr};
  nn::Linear out{nullptr};
};

// ---- DiT: self-attention blocks over the chunk tokens, conditioned by adaLN-Zero.

torch::Tensor modulate(const torch::Tensor& x, const torch::Tensor& shift,
                       const torch::Tensor& scale) {
  return x * (1 + scale.unsqueeze(1)) + shift.unsqueeze(1);
}

nn::Linear zeroLinear(int in, int out) {
  nn::Linear l(in, out);
  torch::NoGradGuard guard;
  l->weight.zero_();
  l->bias.zero_();
  return l;
}

struct DitBlockImpl : nn::Module {
  DitBlockImpl(int d, int heads, int ff) : heads(heads) {
    ln1 =
        register_module("ln1", nn::LayerNorm(nn::LayerNormOptions({d}).elementwise_affine(false)));
    ln2 =
        register_module("ln2", nn::LayerNorm(nn::LayerNormOptions({d}).elementwise_affine(false)));
    qkv = register_module("qkv", nn::Linear(d, 3 * d));
    attn_out = register_module("attn_out", nn::Linear(d, d));
    ff1 = register_module("ff1", nn::Linear(d, ff));
    ff2 = register_module("ff2", nn::Linear(ff, d));
    ada = register_module("ada", zeroLinear(d, 6 * d));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& c) {
    const auto m = ada->forward(c).chunk(6, -1);  // shift, scale, gate for attention, then the MLP
    const auto p = qkv->forward(modulate(ln1->forward(x), m[0], m[1])).chunk(3, -1);
    torch::Tensor y = x + m[2].unsqueeze(1) * attn_out->forward(multiHead(p[0], p[1], p[2], heads));
    return y + m[5].unsqueeze(1) *
                   ff2->forward(
                       torch::gelu(ff1->forward(modulate(ln2->forward(y), m[3], m[4])), "tanh"));
  }
  int heads;
  nn::LayerNorm ln1{nullptr}, ln2{nullptr};
  nn::Linear qkv{nullptr}, attn_out{nullptr}, ff1{nullptr}, ff2{nullptr}, ada{nullptr};
};
TORCH_MODULE(DitBlock);

struct DitNet : ChunkNet {
  explicit DitNet(const ModelConfig& c) {
    const int d = c.d_model;
    cond_proj = register_module("cond_proj", nn::Linear(3 * d, d));
    tokens = register_module("tokens", ChunkTokens(c.dof, c.chunk, d));
    blocks = register_module("blocks", nn::ModuleList());
    for (int i = 0; i < c.head_layers; ++i) blocks->push_back(DitBlock(d, c.heads, c.ff));
    final_ln = register_module("final_ln",
                               nn::LayerNorm(nn::LayerNormOptions({d}).elementwise_affine(false)));
    final_ada = register_module("final_ada", zeroLinear(d, 2 * d));
    out = register_module("out", zeroLinear(d, c.dof));
  }
  HeadState prepare(const torch::Tensor& cond, const torch::Tensor&) override {
    return {cond_proj->forward(cond), {}};
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb,
                        const HeadState& s) override {
    const torch::Tensor c = torch::silu(temb + s.cond);
    torch::Tensor h = tokens->forward(x);
    for (const auto& block : *blocks) h = block->as<DitBlock>()->forward(h, c);
    const auto m = final_ada->forward(c).chunk(2, -1);
    return out->forward(modulate(final_ln->forward(h), m[0], m[1])).reshape({x.size(0), -1});
  }
  nn::Linear cond_proj{nullptr};
  ChunkTokens tokens{nullptr};
  nn::ModuleList blocks{nullptr};
  nn::LayerNorm final_ln{nullptr};
  nn::Linear final_ada{nullptr}, out{nullptr};
};

}  // namespace

std::shared_ptr<ChunkNet> makeChunkNet(const ModelConfig& c) {
  switch (headArchOf(c)) {
    case HeadArch::Unet:
      return std::make_shared<UnetNet>(c);
    case HeadArch::Transformer:
      return std::make_shared<TransformerNet>(c);
    case HeadArch::Dit:
      return std::make_shared<DitNet>(c);
    case HeadArch::Mlp:
      break;
  }
  throw Error("model config: head_arch mlp is FlowNet's own head, not a chunk network");
}

}  // namespace fmp::policy
