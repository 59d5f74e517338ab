// The ablation heads: each formulation on the toy bimodal target (diffusion and the mixture keep
// both modes, regression collapses to the mean), parameter counts against a hand formula, a
// model file round trip per head and architecture, and the refusals.
#include "heads.h"

#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>

#include <iostream>

#include "db/fixtures.h"
#include "fmp/policy/policy.h"
#include "fmp/policy/train.h"
#include "model.h"

namespace fmp::policy {
namespace {

using db::test::errorMessage;
using db::test::hasSubstr;
using db::test::TempDir;

using fmp::test::ur5e;

// ---------------------------------------------------------------- the toy target
// Modes at (-2, 0) and (2, 0), sigma 0.2: the flow toy test's target (policy_test.cpp).
torch::Tensor toyData(int64_t n, at::Generator& gen) {
  const torch::Tensor side = torch::randint(0, 2, {n, 1}, gen).to(torch::kFloat32) * 4.0 - 2.0;
  return torch::cat({side, torch::zeros({n, 1})}, -1) + 0.2 * torch::randn({n, 2}, gen);
}

struct ModeShares {
  double left, near_mode, in_gap;
};

ModeShares sharesOf(const torch::Tensor& x) {
  const torch::Tensor xs = x.select(1, 0);
  return {(xs < 0).to(torch::kFloat64).mean().item<double>(),
          (((xs.abs() - 2.0).abs() < 0.6) & (x.select(1, 1).abs() < 0.6))
              .to(torch::kFloat64)
              .mean()
              .item<double>(),
          (xs.abs() < 1.0).to(torch::kFloat64).mean().item<double>()};
}

void expectBothModes(const ModeShares& s, const char* what) {
  std::cout << what << ": left " << s.left << ", near a mode " << s.near_mode << ", in the gap "
            << s.in_gap << "\n";
  EXPECT_GT(s.left, 0.35) << what;
  EXPECT_LT(s.left, 0.65) << what;
  EXPECT_GT(s.near_mode, 0.80) << what;
  EXPECT_LT(s.in_gap, 0.08) << what;  // one Gaussian at the mean would put ~40 % here
}

TEST(Heads, DiffusionOnTheToyTargetKeepsBothModesWithDdpmAndDdim) {
  torch::manual_seed(0);
  torch::set_num_threads(1);
  torch::nn::Sequential net(torch::nn::Linear(2 + 16, 128), torch::nn::SiLU(),
                            torch::nn::Linear(128, 128), torch::nn::SiLU(),
                            torch::nn::Linear(128, 2));
  const DiffusionSchedule schedule(100);
  auto eps = [&](const torch::Tensor& x, const torch::Tensor& tau) {
    return net->forward(torch::cat({x, timeFeatures(tau, 16).expand({x.size(0), 16})}, -1));
  };
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(2e-3));
  auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
  for (int step = 0; step < 2500; ++step) {
    const torch::Tensor x0 = toyData(256, gen), e = torch::randn({256, 2}, gen);
    const torch::Tensor t = diffusionStepOf(torch::rand({256}, gen), schedule);
    const torch::Tensor loss =
        maskedSquaredError(eps(diffusionNoised(x0, e, t, schedule), diffusionTau(t, schedule)), e,
                           torch::ones({256, 2}));
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  torch::NoGradGuard guard;
  expectBothModes(sharesOf(diffusionSample(eps, torch::randn({2000, 2}, gen), schedule, 100, gen)),
                  "DDPM, 100 steps");
  expectBothModes(sharesOf(diffusionSample(eps, torch::randn({2000, 2}, gen), schedule, 20, gen)),
                  "DDIM, 20 steps");
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          diffusionSample(eps, torch::zeros({1, 2}), schedule, 0, gen);
                        }),
                        "denoising steps must be 1..100 (the model's DDPM steps), got 0"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          diffusionSample(eps, torch::zeros({1, 2}), schedule, 101, gen);
                        }),
                        "got 101"));
}

TEST(Heads, MixtureOnTheToyTargetKeepsBothModesAndRegressionCollapsesToTheMean) {
  torch::manual_seed(0);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(12);
  // Unconditional heads: their outputs are free parameters, one row broadcast over the batch.
  const int64_t k = 4;
  torch::Tensor mixture = (torch::randn({1, gmmOutputs(k, 2)}) * 0.5).requires_grad_(true);
  torch::Tensor chunk = torch::zeros({1, 2}).requires_grad_(true);
  torch::optim::Adam opt({mixture, chunk}, torch::optim::AdamOptions(2e-2));
  for (int step = 0; step < 1500; ++step) {
    const torch::Tensor x0 = toyData(256, gen), ones = torch::ones({256, 2});
    const torch::Tensor loss = gmmLoss(mixture.expand({256, -1}), x0, ones, k) +
                               maskedSquaredError(chunk.expand({256, -1}), x0, ones);
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  torch::NoGradGuard guard;
  expectBothModes(sharesOf(gmmSample(mixture.expand({2000, -1}), k, gen, 1.0)), "GMM, K = 4");
  // Regression: one answer, the data's mean, in the gap between the modes.
  const torch::Tensor mean = chunk.detach()[0];
  std::cout << "regression: (" << mean[0].item<double>() << ", " << mean[1].item<double>() << ")\n";
  EXPECT_LT(mean.abs().max().item<double>(), 0.25);
  EXPECT_DOUBLE_EQ(sharesOf(chunk.detach().expand({10, -1})).in_gap, 1.0);
  // Masked entries do not count: a mixture that is wrong only there has the same loss.
  const torch::Tensor x0 = toyData(8, gen), mask = torch::tensor({1.0f, 0.0f}).expand({8, 2});
  torch::Tensor off = x0.clone();
  off.select(1, 1).fill_(100.0);
  EXPECT_FLOAT_EQ(gmmLoss(mixture.expand({8, -1}), x0, mask, k).item<float>(),
                  gmmLoss(mixture.expand({8, -1}), off, mask, k).item<float>());
}

// ---------------------------------------------------------------- parameter counts
int64_t linear(int64_t in, int64_t out, bool bias = true) { return in * out + (bias ? out : 0); }
int64_t conv(int64_t in, int64_t out, int64_t k) { return in * out * k + out; }

/// The parameter count written out layer by layer from the architecture's description
/// (policy/README.md), independently of the modules.
int64_t expectedParameters(const ModelConfig& c) {
  const int64_t d = c.d_model, dof = c.dof, hd = c.chunk * c.dof, hh = c.head_hidden, ff = c.ff;
  int64_t n = linear(dof, d) + linear(d, d);  // q_embed
  n += linear(3, 32) + linear(32, 64) + linear(3 + 64, 128) + linear(128, d) +
       linear(3, d);  // robot encoder
  n += linear(3, 64) + linear(64, 64) + linear(64, 128) + linear(3 + 128, 256) + linear(256, 512) +
       linear(512, d) + linear(3, d);
  n += 4 * d;  // token types
  n += c.layers * (2 * 2 * d + linear(d, 3 * d) + linear(d, d) + linear(d, ff) + linear(ff, d));
  n += 2 * d;  // final LayerNorm
  const bool iterative = c.head == "flow" || c.head == "diffusion";
  if (iterative) n += linear(c.time_embed, d) + linear(d, d);
  if (c.head_arch == "mlp") {
    const int64_t out = c.head == "gmm" ? c.gmm_components * (1 + 2 * hd) : hd;
    if (iterative) n += linear(hd, hh, false) + linear(d, hh, false);
    return n + linear(3 * d, hh) + (c.head_layers - 1) * linear(hh, hh) + linear(hh, out);
  }
  if (c.head_arch == "unet") {
    const int64_t c1 = c.unet_channels, c2 = 2 * c1;
    auto film = [&](int64_t in, int64_t out) {
      return conv(in, out, 3) + conv(out, out, 3) + 4 * out + linear(d, 2 * out) +
             (in != out ? conv(in, out, 1) : 0);
    };
    return n + linear(3 * d, d) + film(dof, c1) + conv(c1, c1, 3) + film(c1, c2) + film(c2, c2) +
           conv(c2, c2, 4) + film(c2 + c1, c1) + conv(c1, dof, 1);
  }
  const int64_t tokens = linear(dof, d) + c.chunk * d;
  if (c.head_arch == "transformer") {
    const int64_t block = 3 * 2 * d + linear(d, 3 * d) + linear(d, d) + linear(d, d) +
                          linear(d, 2 * d) + linear(d, d) + linear(d, ff) + linear(ff, d);
    return n + tokens + c.head_layers * block + 2 * d + linear(d, dof);
  }
  const int64_t block =
      linear(d, 3 * d) + linear(d, d) + linear(d, ff) + linear(ff, d) + linear(d, 6 * d);  // dit
  return n + linear(3 * d, d) + tokens + c.head_layers * block + linear(d, 2 * d) + linear(d, dof);
}

std::vector<ModelConfig> everyHead(ModelConfig base) {
  std::vector<ModelConfig> out;
  for (const char* head : {"flow", "diffusion"}) {
    for (const std::string& arch : headArchNames()) {
      base.head = head;
      base.head_arch = arch;
      out.push_back(base);
    }
  }
  base.head_arch = "mlp";
  for (const char* head : {"gmm", "regression"}) {
    base.head = head;
    out.push_back(base);
  }
  return out;
}

TEST(Heads, ParameterCountsFollowTheFormulaForEveryHeadAndArchitecture) {
  ModelConfig shipped;  // the shipped model's H = 32
  shipped.chunk = 32;
  shipped.rollout = 128;
  std::cout << "head        arch          parameters\n";
  for (const ModelConfig& c : everyHead(shipped)) {
    const int64_t n = countParameters(c);
    std::cout << c.head << std::string(12 - c.head.size(), ' ') << c.head_arch
              << std::string(14 - c.head_arch.size(), ' ') << n << "\n";
    EXPECT_EQ(n, expectedParameters(c)) << c.head << "/" << c.head_arch;
  }
  // The flow/MLP default is FMP's network, unchanged by the other heads.
  EXPECT_EQ(countParameters(ModelConfig{}), expectedParameters(ModelConfig{}));
}

// ---------------------------------------------------------------- files and refusals
ModelConfig tinyConfig() {
  ModelConfig c;
  c.d_model = 32;
  c.heads = 2;
  c.layers = 1;
  c.ff = 64;
  c.head_hidden = 64;
  c.scene_points = 128;
  c.scene_sa1_centers = 32;
  c.scene_tokens = 4;
  c.robot_points = 64;
  c.robot_sa1_centers = 16;
  c.robot_tokens = 8;
  c.unet_channels = 16;
  c.diffusion_steps = 20;
  c.gmm_components = 3;
  return c;
}

TEST(Heads, EveryHeadSavesLoadsAndSamplesTheSameCandidates) {
  TempDir dir;
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(6), goal = Eigen::VectorXd::Constant(6, 0.3);
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 200; ++i)
    cloud.emplace_back(0.4f + 0.001f * i, -0.2f, 0.1f * static_cast<float>(i % 7));
  for (const ModelConfig& c : everyHead(tinyConfig())) {
    const std::string what = c.head + "/" + c.head_arch,
                      path = dir.file(c.head + "-" + c.head_arch + ".pt");
    // The file keeps the head: its parameters come back exactly, and the loader needs no flag.
    torch::manual_seed(9);
    FlowNet net(c);
    saveModelFile(path, net, {{"config", c.toJson()}});
    ModelFile file = openModelFile(path);
    const ModelConfig back = ModelConfig::fromJson(file.metadata.at("config"), path);
    EXPECT_EQ(back.head, c.head) << what;
    EXPECT_EQ(back.head_arch, c.head_arch) << what;
    FlowNet loaded(back);
    loadModelParameters(file, loaded);
    const auto a = net->named_parameters(), b = loaded->named_parameters();
    ASSERT_EQ(a.size(), b.size()) << what;
    for (const auto& p : a)
      EXPECT_TRUE(torch::equal(p.value(), b[p.key()])) << what << " " << p.key();
    // Sampling through FlowPolicy: the same seed gives the same candidates from two loads.
    const std::string policy_path = dir.file("p-" + c.head + "-" + c.head_arch + ".pt");
    writeUntrainedModel(c, ur5e(), policy_path, 3);
    const auto p1 = FlowPolicy::load(policy_path, ur5e()),
               p2 = FlowPolicy::load(policy_path, ur5e());
    EXPECT_EQ(p1->head(), c.head);
    SampleSettings s;
    s.candidates = 4;
    s.flow_steps = 3;
    s.denoise_steps = c.head == "diffusion" ? 5 : 0;  // DDIM on 5 of the 20 steps
    const Candidates x = p1->sample({start, goal, cloud}, s),
                     y = p2->sample({start, goal, cloud}, s);
    ASSERT_EQ(x.paths.size(), 4u) << what;
    ASSERT_EQ(x.paths[0].size(), static_cast<size_t>(c.rollout + 1)) << what;
    for (size_t i = 0; i < x.paths.size(); ++i) EXPECT_EQ(x.paths[i], y.paths[i]) << what;
    if (c.head == "regression") {
      // Deterministic: every candidate is the same chunk (up to a batched product's last bits).
      double furthest = 0;
      for (size_t t = 0; t < x.paths[0].size(); ++t)
        furthest = std::max(furthest, (x.paths[0][t] - x.paths[3][t]).cwiseAbs().maxCoeff());
      EXPECT_LT(furthest, 1e-5) << "regression is deterministic";
    } else {
      EXPECT_NE(x.paths[0].back(), x.paths[3].back())
          << what << ": independent draws per candidate";
    }
    if (c.head == "diffusion") {
      s.denoise_steps = 0;  // DDPM, all 20 steps
      EXPECT_EQ(p1->sample({start, goal, cloud}, s).paths.size(), 4u);
      s.denoise_steps = 21;
      EXPECT_TRUE(hasSubstr(errorMessage([&] {
                              p1->sample({start, goal, cloud}, s);
                            }),
                            "denoising steps must be 1..20"));
    }
    if (c.head == "flow") {
      s.flow_steps = 0;
      EXPECT_TRUE(hasSubstr(errorMessage([&] {
                              p1->sample({start, goal, cloud}, s);
                            }),
                            "flow steps must be > 0, got 0"));
    }
  }
}

/// The largest joint difference between two paths over their common waypoints.
double furthestApart(const JointPath& a, const JointPath& b) {
  double d = 0;
  for (size_t t = 0; t < std::min(a.size(), b.size()); ++t)
    d = std::max(d, (a[t] - b[t]).cwiseAbs().maxCoeff());
  return d;
}

TEST(Heads, TheSharedFirstCallAndTheEarlyExitKeepEveryCandidatesSamples) {
  TempDir dir;
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(6), goal = Eigen::VectorXd::Constant(6, 0.3);
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 200; ++i)
    cloud.emplace_back(0.4f + 0.001f * i, -0.2f, 0.1f * static_cast<float>(i % 7));
  for (ModelConfig c : everyHead(tinyConfig())) {
    c.rollout = 48;  // three policy calls
    const std::string what = c.head + "/" + c.head_arch,
                      path = dir.file("s-" + c.head + "-" + c.head_arch + ".pt");
    writeUntrainedModel(c, ur5e(), path, 5, 0.05);
    const auto policy = FlowPolicy::load(path, ur5e());
    SampleSettings s;
    s.flow_steps = 3;
    s.denoise_steps = c.head == "diffusion" ? 5 : 0;
    s.candidates = 1;
    const Candidates one = policy->sample({start, goal, cloud}, s);
    s.candidates = 6;
    const Candidates six = policy->sample({start, goal, cloud}, s);
    ASSERT_EQ(six.paths.size(), 6u) << what;
    // The first call encodes the start once for all six; candidate 0 is what a batch of one
    // (nothing shared) gives, up to a batched product's last bits. (The mixture head draws its
    // components row by row, so its batch of one draws other numbers.)
    if (c.head != "gmm") EXPECT_LT(furthestApart(one.paths[0], six.paths[0]), 1e-4) << what;
    if (c.head != "flow" && c.head != "regression") continue;
    // Early exit: a candidate ends at the first waypoint `done` accepts; every path is a
    // prefix of its full roll-out, so the others' samples are unchanged. The bar on q0 lies
    // between the third and fourth candidates' largest q0, so three end early.
    std::vector<double> highest;
    for (const JointPath& p : six.paths) {
      double m = -1e9;
      for (size_t t = 1; t < p.size(); ++t) m = std::max(m, p[t][0]);
      highest.push_back(m);
    }
    std::sort(highest.begin(), highest.end());
    const double bar = 0.5 * (highest[2] + highest[3]);
    int calls = 0;
    s.done = [&](const Eigen::VectorXd& q) {
      ++calls;
      return q[0] > bar;
    };
    const Candidates cut = policy->sample({start, goal, cloud}, s);
    int ended_early = 0;
    for (size_t i = 0; i < 6; ++i) {
      const JointPath& full = six.paths[i];
      size_t first = full.size() - 1;
      bool crossed = false;
      for (size_t t = 1; t < full.size() && !crossed; ++t) {
        crossed = full[t][0] > bar;
        if (crossed) first = t;
      }
      ASSERT_EQ(cut.paths[i].size(), first + 1) << what << " candidate " << i;
      EXPECT_LT(furthestApart(cut.paths[i], full), 1e-4) << what << " candidate " << i;
      ended_early += crossed;
    }
    EXPECT_GT(calls, 0) << what;
    if (c.head == "flow") EXPECT_EQ(ended_early, 3) << what;
  }
}

TEST(Heads, BadHeadSettingsAreRefusedWithTheField) {
  ModelConfig c = tinyConfig();
  c.head = "gmm";
  c.gmm_components = 0;
  EXPECT_TRUE(hasSubstr(errorMessage([&] { c.validate(); }),
                        "the gmm head needs gmm_components K >= 1, got 0"));
  c.gmm_components = 2;
  c.head_arch = "unet";
  EXPECT_TRUE(hasSubstr(errorMessage([&] { c.validate(); }), "the gmm head has an MLP only"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          ModelConfig::fromJson({{"head", "vae"}}, "m.json");
                        }),
                        "head 'vae' is not one of flow, diffusion, gmm, regression"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          ModelConfig::fromJson({{"head_arch", 3}}, "m.json");
                        }),
                        "m.json: model.head_arch must be a string"));
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] {
                  ModelConfig::fromJson({{"diffusion_steps", 0}, {"head", "diffusion"}}, "m.json");
                }),
                "diffusion_steps >= 1, got 0"));
  ModelConfig odd = tinyConfig();
  odd.head_arch = "unet";
  odd.chunk = 15;
  odd.rollout = 60;
  EXPECT_TRUE(hasSubstr(errorMessage([&] { odd.validate(); }), "chunk H must be even, got 15"));
  // A model file from before the heads reads as flow / mlp.
  nlohmann::json old = ModelConfig{}.toJson();
  old.erase("head");
  old.erase("head_arch");
  old.erase("gmm_components");
  const ModelConfig read = ModelConfig::fromJson(old, "old.pt");
  EXPECT_EQ(read.head, "flow");
  EXPECT_EQ(read.head_arch, "mlp");
}

}  // namespace
}  // namespace fmp::policy
