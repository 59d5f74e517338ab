// Flow Motion Policy inference time per problem: N candidates x T = 64 steps x 20 Euler steps,
// default architecture (untrained weights cost the same as trained ones).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>

#include "fmp/core/rng.h"
#include "fmp/policy/policy.h"
#include "fmp/policy/train.h"

namespace {

const fmp::RobotModel& ur5e() {
  static const fmp::RobotModel model =
      fmp::RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  return model;
}

fmp::policy::FlowPolicy& policy() {
  static std::unique_ptr<fmp::policy::FlowPolicy> p = [] {
    const std::string path =
        (std::filesystem::temp_directory_path() / "fmp_policy_bench.pt").string();
    fmp::policy::writeUntrainedModel(fmp::policy::ModelConfig{}, ur5e(), path);
    return fmp::policy::FlowPolicy::load(path, ur5e());
  }();
  return *p;
}

/// A 4096-point scene cloud: a table top and a few boxes' worth of points.
std::vector<Eigen::Vector3f> sceneCloud() {
  fmp::Rng rng(4);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 4096; ++i) {
    const float x = static_cast<float>(fmp::uniform01(rng) * 1.2 - 0.6),
                y = static_cast<float>(fmp::uniform01(rng) * 0.8 + 0.2);
    const float z = i % 4 == 0 ? static_cast<float>(fmp::uniform01(rng) * 0.3) : 0.0f;
    pts.emplace_back(x, y, z);
  }
  return pts;
}

/// One query for every benchmark: a base-joint swing of 2.4 rad over the scene cloud.
fmp::policy::PolicyQuery benchQuery() {
  fmp::policy::PolicyQuery q;
  q.start = Eigen::VectorXd::Zero(6);
  q.start << -1.2, -1.2, 1.6, -1.9, -1.57, 0.0;
  q.goal = q.start;
  q.goal[0] = 1.2;
  q.scene_points = sceneCloud();
  return q;
}

void BM_PolicySample(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
  fmp::policy::setTorchThreads(threads);
  const fmp::policy::PolicyQuery q = benchQuery();
  fmp::policy::SampleSettings s;
  s.candidates = static_cast<int>(state.range(0));
  s.flow_steps = 20;
  double scene_s = 0.0, rollout_s = 0.0;
  for (auto _ : state) {
    const fmp::policy::Candidates c = policy().sample(q, s);
    benchmark::DoNotOptimize(c.paths.data());
    scene_s += c.times.scene_encode_s;
    rollout_s += c.times.rollout_s;
    ++s.seed;
  }
  state.counters["scene_ms"] = 1e3 * scene_s / static_cast<double>(state.iterations());
  state.counters["rollout_ms"] = 1e3 * rollout_s / static_cast<double>(state.iterations());
  state.counters["params"] =
      static_cast<double>(policy().metadata().at("stats").at("parameters").get<int64_t>());
}
// Args: {N candidates, torch threads}
BENCHMARK(BM_PolicySample)
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({100, 1})
    ->Args({100, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The ablation's variants at the shipped model's H = 32, T = 128 (4 policy calls per rollout):
/// head, network, and the sampler's steps (flow: Euler; diffusion: 100 = DDPM, fewer = DDIM).
struct Variant {
  const char* head;
  const char* arch;
  int steps;
};
const std::vector<Variant>& variants() {
  static const std::vector<Variant> v{
      {"flow", "mlp", 20},         {"flow", "unet", 20},
      {"flow", "transformer", 20}, {"flow", "dit", 20},
      {"diffusion", "mlp", 100},   {"diffusion", "mlp", 10},
      {"diffusion", "unet", 100},  {"diffusion", "transformer", 100},
      {"diffusion", "dit", 100},   {"gmm", "mlp", 0},
      {"regression", "mlp", 0}};
  return v;
}

fmp::policy::FlowPolicy& variantPolicy(size_t i) {
  static std::map<size_t, std::unique_ptr<fmp::policy::FlowPolicy>> loaded;
  auto& p = loaded[i];
  if (!p) {
    fmp::policy::ModelConfig c;
    c.chunk = 32;
    c.rollout = 128;
    c.head = variants()[i].head;
    c.head_arch = variants()[i].arch;
    const std::string path =
        (std::filesystem::temp_directory_path() / ("fmp_head_bench_" + std::to_string(i) + ".pt"))
            .string();
    fmp::policy::writeUntrainedModel(c, ur5e(), path);
    p = fmp::policy::FlowPolicy::load(path, ur5e());
  }
  return *p;
}

/// Per-call sampling time of each ablation variant (one thread, as fmp eval's workers run).
void BM_HeadSample(benchmark::State& state) {
  const size_t i = static_cast<size_t>(state.range(0));
  const Variant& v = variants()[i];
  fmp::policy::setTorchThreads(1);
  const fmp::policy::PolicyQuery q = benchQuery();
  fmp::policy::SampleSettings s;
  s.candidates = static_cast<int>(state.range(1));
  if (std::string(v.head) == "flow") s.flow_steps = v.steps;
  if (std::string(v.head) == "diffusion") s.denoise_steps = v.steps;
  fmp::policy::FlowPolicy& policy = variantPolicy(i);
  for (auto _ : state) {
    const fmp::policy::Candidates c = policy.sample(q, s);
    benchmark::DoNotOptimize(c.paths.data());
    ++s.seed;
  }
  state.SetLabel(std::string(v.head) + "/" + v.arch +
                 (v.steps > 0 ? " steps " + std::to_string(v.steps) : ""));
  state.counters["params"] =
      static_cast<double>(policy.metadata().at("stats").at("parameters").get<int64_t>());
}
void headArgs(benchmark::internal::Benchmark* b) {
  for (int64_t i = 0; i < static_cast<int64_t>(variants().size()); ++i) {
    b->Args({i, 1});
    b->Args({i, 100});
  }
}
// Args: {variant, N candidates}
BENCHMARK(BM_HeadSample)->Apply(headArgs)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
