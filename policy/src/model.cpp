// The Flow Motion Policy network (see model.h); its file format is model_file.cpp.
#include "model.h"

#include <ATen/Parallel.h>

#include <Eigen/Core>
#include <cmath>

#include "fmp/core/error.h"

namespace fmp::policy {

namespace nn = torch::nn;

torch::Tensor gatherRows(const torch::Tensor& x, const torch::Tensor& idx) {
  const int64_t b = x.size(0), c = x.size(2);
  if (idx.dim() == 1) return x.index_select(1, idx);
  std::vector<int64_t> out_shape = idx.sizes().vec();
  const torch::Tensor flat = idx.reshape({b, -1});
  const torch::Tensor rows = torch::gather(x, 1, flat.unsqueeze(-1).expand({b, flat.size(1), c}));
  out_shape.push_back(c);
  return rows.view(out_shape);
}

namespace {

torch::Tensor gatherGroups(const torch::Tensor& x, const torch::Tensor& groups) {
  // Shared [K,k]: index_select the flattened indices, then view [B,K,k,C].
  if (groups.dim() == 2) {
    return x.index_select(1, groups.reshape({-1}))
        .view({x.size(0), groups.size(0), groups.size(1), x.size(2)});
  }
  return gatherRows(x, groups);
}

nn::Sequential mlp(int in, const std::vector<int>& widths, bool last_activation) {
  nn::Sequential s;
  int prev = in;
  for (size_t i = 0; i < widths.size(); ++i) {
    s->push_back(nn::Linear(prev, widths[i]));
    if (i + 1 < widths.size() || last_activation)
      s->push_back(nn::ReLU(nn::ReLUOptions().inplace(true)));
    prev = widths[i];
  }
  return s;
}

}  // namespace

SetAbstractionImpl::SetAbstractionImpl(int in_features, const std::vector<int>& widths, double r)
    : radius(r) {
  mlp = register_module("mlp", policy::mlp(3 + in_features, widths, true));
}

std::pair<torch::Tensor, torch::Tensor> SetAbstractionImpl::forward(const torch::Tensor& points,
                                                                    const torch::Tensor& features,
                                                                    const torch::Tensor& centres,
                                                                    const torch::Tensor& groups) {
  const torch::Tensor centre_xyz = gatherRows(points, centres);  // [B,K,3]
  torch::Tensor rel = (gatherGroups(points, groups) - centre_xyz.unsqueeze(2)) * (1.0 / radius);
  if (features.defined()) rel = torch::cat({rel, gatherGroups(features, groups)}, -1);
  return {centre_xyz, std::get<0>(mlp->forward(rel).max(2))};
}

CloudEncoderImpl::CloudEncoderImpl(const std::vector<int>& w1, const std::vector<int>& w2,
                                   double r1, double r2, int d_model) {
  sa1 = register_module("sa1", SetAbstraction(0, w1, r1));
  sa2 = register_module("sa2", SetAbstraction(w1.back(), w2, r2));
  proj = register_module("proj", nn::Linear(w2.back(), d_model));
  pos = register_module("pos", nn::Linear(3, d_model));
}

torch::Tensor CloudEncoderImpl::forward(const torch::Tensor& points, const torch::Tensor& c1,
                                        const torch::Tensor& g1, const torch::Tensor& c2,
                                        const torch::Tensor& g2) {
  auto [x1, f1] = sa1->forward(points, torch::Tensor(), c1, g1);
  auto [x2, f2] = sa2->forward(x1, f1, c2, g2);
  return proj->forward(f2) + pos->forward(x2);
}

namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatMap = Eigen::Map<RowMat>;
using ConstMatMap = Eigen::Map<const RowMat>;

/// softmax(Q K^T * scale) V for n independent blocks (Q [lq, dh], K and V [lk, dh]); P (n x lq x
/// lk) is kept for backward.
void attentionForward(const float* q, const float* k, const float* v, float* o, float* p, int64_t n,
                      int64_t lq, int64_t lk, int64_t dh, float scale) {
  at::parallel_for(0, n, 8, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      ConstMatMap Q(q + b * lq * dh, lq, dh), K(k + b * lk * dh, lk, dh),
          V(v + b * lk * dh, lk, dh);
      MatMap P(p + b * lq * lk, lq, lk), O(o + b * lq * dh, lq, dh);
      P.noalias() = Q * K.transpose();
      P *= scale;
      for (int64_t i = 0; i < lq; ++i) {
        auto row = P.row(i);
        row = (row.array() - row.maxCoeff()).exp();
        row /= row.sum();
      }
      O.noalias() = P * V;
    }
  });
}

/// Scaled dot-product attention with a hand-written backward: LibTorch 1.13's CPU bmm loops
/// over the batch with one BLAS call per matrix (~60 us each here), which made attention over
/// 100 candidates x 4 heads the policy's main cost. Eigen on the small blocks is ~20x faster.
struct AttentionFunction : torch::autograd::Function<AttentionFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& q_in,
                               const torch::Tensor& k_in, const torch::Tensor& v_in) {
    const torch::Tensor q = q_in.contiguous(), k = k_in.contiguous(), v = v_in.contiguous();
    const int64_t n = q.size(0), lq = q.size(1), lk = k.size(1), dh = q.size(2);
    torch::Tensor o = torch::empty_like(q), p = torch::empty({n, lq, lk}, q.options());
    attentionForward(q.data_ptr<float>(), k.data_ptr<float>(), v.data_ptr<float>(),
                     o.data_ptr<float>(), p.data_ptr<float>(), n, lq, lk, dh,
                     static_cast<float>(1.0 / std::sqrt(static_cast<double>(dh))));
    ctx->save_for_backward({q, k, v, p});
    return o;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &q = saved[0], &k = saved[1], &v = saved[2], &p = saved[3];
    const torch::Tensor go = grads[0].contiguous();
    const int64_t n = q.size(0), lq = q.size(1), lk = k.size(1), dh = q.size(2);
    const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(dh)));
    torch::Tensor gq = torch::empty_like(q), gk = torch::empty_like(k), gv = torch::empty_like(v);
    const float *qp = q.data_ptr<float>(), *kp = k.data_ptr<float>(), *vp = v.data_ptr<float>(),
                *pp = p.data_ptr<float>(), *gop = go.data_ptr<float>();
    float *gqp = gq.data_ptr<float>(), *gkp = gk.data_ptr<float>(), *gvp = gv.data_ptr<float>();
    at::parallel_for(0, n, 8, [&](int64_t b0, int64_t b1) {
      RowMat dp(lq, lk);
      for (int64_t b = b0; b < b1; ++b) {
        ConstMatMap Q(qp + b * lq * dh, lq, dh), K(kp + b * lk * dh, lk, dh),
            V(vp + b * lk * dh, lk, dh);
        ConstMatMap P(pp + b * lq * lk, lq, lk), dO(gop + b * lq * dh, lq, dh);
        MatMap dQ(gqp + b * lq * dh, lq, dh), dK(gkp + b * lk * dh, lk, dh),
            dV(gvp + b * lk * dh, lk, dh);
        dV.noalias() = P.transpose() * dO;
        dp.noalias() = dO * V.transpose();
        // dS = P o (dP - rowsum(dP o P)), then through the scale.
        const Eigen::VectorXf dot = (dp.array() * P.array()).rowwise().sum();
        dp = (P.array() * (dp.array().colwise() - dot.array())) * scale;
        dQ.noalias() = dp * K;
        dK.noalias() = dp.transpose() * Q;
      }
    });
    return {gq, gk, gv};
  }
};

}  // namespace

torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
  if (!q.device().is_cpu() || q.scalar_type() != torch::kFloat32) {
    const double scale = 1.0 / std::sqrt(static_cast<double>(q.size(-1)));
    return torch::matmul(torch::softmax(torch::matmul(q, k.transpose(-2, -1)) * scale, -1), v);
  }
  if (torch::GradMode::is_enabled() &&
      (q.requires_grad() || k.requires_grad() || v.requires_grad()))
    return AttentionFunction::apply(q, k, v);
  const torch::Tensor qc = q.contiguous(), kc = k.contiguous(), vc = v.contiguous();
  const int64_t n = q.size(0), lq = q.size(1), lk = k.size(1), dh = q.size(2);
  torch::Tensor o = torch::empty_like(qc), p = torch::empty({n, lq, lk}, qc.options());
  attentionForward(qc.data_ptr<float>(), kc.data_ptr<float>(), vc.data_ptr<float>(),
                   o.data_ptr<float>(), p.data_ptr<float>(), n, lq, lk, dh,
                   static_cast<float>(1.0 / std::sqrt(static_cast<double>(dh))));
  return o;
}

EncoderBlockImpl::EncoderBlockImpl(int d, int h, int ff) : heads(h) {
  ln1 = register_module("ln1", nn::LayerNorm(nn::LayerNormOptions({d})));
  ln2 = register_module("ln2", nn::LayerNorm(nn::LayerNormOptions({d})));
  qkv = register_module("qkv", nn::Linear(d, 3 * d));
  out = register_module("out", nn::Linear(d, d));
  ff1 = register_module("ff1", nn::Linear(d, ff));
  ff2 = register_module("ff2", nn::Linear(ff, d));
}

torch::Tensor EncoderBlockImpl::forward(const torch::Tensor& x) {
  const int64_t b = x.size(0), l = x.size(1), d = x.size(2), dh = d / heads;
  const torch::Tensor parts =
      qkv->forward(ln1->forward(x)).view({b, l, 3, heads, dh}).permute({2, 0, 3, 1, 4});
  const torch::Tensor q = parts[0], k = parts[1], v = parts[2];  // [B,heads,L,dh]
  const torch::Tensor o = attention(q.reshape({b * heads, l, dh}), k.reshape({b * heads, l, dh}),
                                    v.reshape({b * heads, l, dh}))
                              .view({b, heads, l, dh})
                              .transpose(1, 2)
                              .reshape({b, l, d});
  const torch::Tensor y = x + out->forward(o);
  return y + ff2->forward(torch::gelu(ff1->forward(ln2->forward(y)), "tanh"));
}

FlowNetImpl::FlowNetImpl(const ModelConfig& c) : config(c), head(headOf(c)), arch(headArchOf(c)) {
  const int d = c.d_model;
  q_embed = register_module("q_embed",
                            nn::Sequential(nn::Linear(c.dof, d), nn::SiLU(), nn::Linear(d, d)));
  robot_encoder =
      register_module("robot_encoder", CloudEncoder(std::vector<int>{32, 64}, std::vector<int>{128},
                                                    c.robot_sa1_radius, c.robot_sa2_radius, d));
  scene_encoder = register_module(
      "scene_encoder", CloudEncoder(std::vector<int>{64, 64, 128}, std::vector<int>{256, 512},
                                    c.scene_sa1_radius, c.scene_sa2_radius, d));
  token_type = register_parameter("token_type", torch::randn({4, d}) * 0.02);
  blocks = register_module("blocks", nn::ModuleList());
  for (int i = 0; i < c.layers; ++i) blocks->push_back(EncoderBlock(d, c.heads, c.ff));
  final_ln = register_module("final_ln", nn::LayerNorm(nn::LayerNormOptions({d})));
  if (iterativeHead(head))
    time_mlp = register_module(
        "time_mlp", nn::Sequential(nn::Linear(c.time_embed, d), nn::SiLU(), nn::Linear(d, d)));
  if (head == Head::Diffusion) schedule = std::make_unique<DiffusionSchedule>(c.diffusion_steps);
  if (arch != HeadArch::Mlp) {
    chunk_net = register_module("chunk_net", makeChunkNet(c));
    return;
  }
  const int hd = c.chunk * c.dof;
  const int64_t outputs = head == Head::Gmm ? gmmOutputs(c.gmm_components, hd) : hd;
  if (iterativeHead(head)) {
    head_x =
        register_module("head_x", nn::Linear(nn::LinearOptions(hd, c.head_hidden).bias(false)));
    head_t = register_module("head_t", nn::Linear(nn::LinearOptions(d, c.head_hidden).bias(false)));
  }
  head_c = register_module("head_c", nn::Linear(3 * d, c.head_hidden));
  head_rest = register_module("head_rest", nn::Sequential());
  head_rest->push_back(nn::SiLU());
  for (int i = 1; i < c.head_layers; ++i) {
    head_rest->push_back(nn::Linear(c.head_hidden, c.head_hidden));
    head_rest->push_back(nn::SiLU());
  }
  head_rest->push_back(nn::Linear(c.head_hidden, outputs));
}

torch::Tensor FlowNetImpl::encodeScene(const torch::Tensor& points, const CloudIndex& i) {
  return scene_encoder->forward(points, i.c1, i.g1, i.c2, i.g2) + token_type[3];
}

Encoded FlowNetImpl::encode(const torch::Tensor& q, const torch::Tensor& goal,
                            const torch::Tensor& robot_points, const CloudIndex& ri,
                            const torch::Tensor& scene_tokens) {
  const torch::Tensor hq = (q_embed->forward(q) + token_type[0]).unsqueeze(1);
  const torch::Tensor hg = (q_embed->forward(goal) + token_type[1]).unsqueeze(1);
  const torch::Tensor hr =
      robot_encoder->forward(robot_points, ri.c1, ri.g1, ri.c2, ri.g2) + token_type[2];
  torch::Tensor x = torch::cat({hq, hg, hr, scene_tokens.expand({q.size(0), -1, -1})}, 1);
  for (const auto& block : *blocks) x = block->as<EncoderBlock>()->forward(x);
  x = final_ln->forward(x);
  return {x, torch::cat({x.select(1, 0), x.select(1, 1), x.mean(1)}, -1)};
}

HeadState FlowNetImpl::prepareHead(const Encoded& e) {
  if (chunk_net) return chunk_net->prepare(e.cond, e.tokens);
  return {head_c->forward(e.cond), {}};
}

torch::Tensor FlowNetImpl::denoise(const torch::Tensor& x, const torch::Tensor& tau,
                                   const HeadState& s) {
  if (!iterativeHead(head)) throw Error("model: the " + config.head + " head does not denoise");
  const torch::Tensor temb = time_mlp->forward(timeFeatures(tau, config.time_embed));
  if (chunk_net) return chunk_net->forward(x, temb, s);
  return head_rest->forward(head_x->forward(x) + head_t->forward(temb) + s.cond);
}

torch::Tensor FlowNetImpl::predict(const HeadState& s) {
  if (iterativeHead(head))
    throw Error("model: the " + config.head +
                " head samples from noise; it predicts nothing directly");
  return head_rest->forward(s.cond);
}

torch::Tensor FlowNetImpl::loss(const Encoded& e, const torch::Tensor& x0,
                                const torch::Tensor& mask, const torch::Tensor& tau,
                                const torch::Tensor& eps) {
  const HeadState s = prepareHead(e);
  switch (head) {
    case Head::Flow:
      return flowMatchingLoss(denoise(flowInterpolate(x0, eps, tau), tau, s), x0, eps, mask);
    case Head::Diffusion: {
      const torch::Tensor t = diffusionStepOf(tau, *schedule);
      return maskedSquaredError(
          denoise(diffusionNoised(x0, eps, t, *schedule), diffusionTau(t, *schedule), s), eps,
          mask);
    }
    case Head::Gmm:
      return gmmLoss(predict(s), x0, mask, config.gmm_components);
    case Head::Regression:
      return maskedSquaredError(predict(s), x0, mask);
  }
  throw Error("model: unknown head");
}

torch::Tensor flowInterpolate(const torch::Tensor& x0, const torch::Tensor& eps,
                              const torch::Tensor& tau) {
  std::vector<int64_t> shape(static_cast<size_t>(x0.dim()), 1);
  shape[0] = tau.size(0);
  const torch::Tensor t = tau.view(shape);
  return (1 - t) * x0 + t * eps;
}

torch::Tensor flowMatchingLoss(const torch::Tensor& v, const torch::Tensor& x0,
                               const torch::Tensor& eps, const torch::Tensor& mask) {
  return maskedSquaredError(v, eps - x0, mask);
}

torch::Tensor eulerSample(
    const std::function<torch::Tensor(const torch::Tensor&, const torch::Tensor&)>& v,
    torch::Tensor x, int steps,
    const std::function<torch::Tensor(const torch::Tensor&, int)>& after,
    const std::function<bool()>& stop) {
  const double dt = 1.0 / steps;
  for (int k = 0; k < steps; ++k) {
    if (stop && stop()) return torch::Tensor();
    const torch::Tensor tau = torch::full({1}, 1.0 - k * dt, x.options());
    x = x - dt * v(x, tau);
    if (after) x = after(x, k);
  }
  return x;
}

int64_t parameterCount(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

CloudIndex toIndex(const Grouping& g, const ModelConfig& c, bool scene,
                   const torch::Device& device) {
  const auto opts = torch::TensorOptions().dtype(torch::kInt64);
  auto make = [&](const std::vector<int64_t>& v, std::vector<int64_t> shape) {
    return torch::from_blob(const_cast<int64_t*>(v.data()), shape, opts).clone().to(device);
  };
  const int64_t k1 = scene ? c.scene_sa1_k : c.robot_sa1_k,
                k2 = scene ? c.scene_sa2_k : c.robot_sa2_k;
  CloudIndex i;
  i.c1 = make(g.sa1_centres, {static_cast<int64_t>(g.sa1_centres.size())});
  i.g1 = make(g.sa1_groups, {static_cast<int64_t>(g.sa1_centres.size()), k1});
  i.c2 = make(g.sa2_centres, {static_cast<int64_t>(g.sa2_centres.size())});
  i.g2 = make(g.sa2_groups, {static_cast<int64_t>(g.sa2_centres.size()), k2});
  return i;
}

CloudIndex stackIndex(const std::vector<const CloudIndex*>& parts) {
  std::vector<torch::Tensor> c1, g1, c2, g2;
  for (const CloudIndex* p : parts) {
    c1.push_back(p->c1);
    g1.push_back(p->g1);
    c2.push_back(p->c2);
    g2.push_back(p->g2);
  }
  return {torch::stack(c1), torch::stack(g1), torch::stack(c2), torch::stack(g2)};
}

void copyParameters(const torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard guard;
  const auto src = from.parameters();
  auto dst = to.parameters();
  for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
}

torch::Tensor vectorTensor(const Eigen::VectorXd& v, const torch::Device& device) {
  std::vector<float> f(v.data(), v.data() + v.size());
  return torch::from_blob(f.data(), {static_cast<int64_t>(f.size())}, torch::kFloat32)
      .clone()
      .to(device);
}

NormalizationTensors::NormalizationTensors(const Normalization& n, const torch::Device& device)
    : q_mean(vectorTensor(n.q_mean, device)),
      q_std(vectorTensor(n.q_std, device)),
      dq_mean(vectorTensor(n.dq_mean, device)),
      dq_std(vectorTensor(n.dq_std, device)) {}

torch::Device parseDevice(const std::string& device) {
  if (device == "cpu") return torch::kCPU;
  if (device == "cuda") {
    if (!torch::cuda::is_available())
      throw Error(
          "--device cuda: this LibTorch build has no usable CUDA device (Debian's libtorch is "
          "CPU-only); use --device cpu");
    return torch::kCUDA;
  }
  throw Error("--device: unknown device '" + device + "' (expected cpu or cuda)");
}

}  // namespace fmp::policy
