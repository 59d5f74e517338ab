// Flow Motion Policy inference time per problem: N candidates x T = 64 steps x 20 Euler steps,
// default architecture (untrained weights cost the same as trained ones).
#include <benchmark/benchmark.h>

#include <filesystem>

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
    const std::string path = (std::filesystem::temp_directory_path() / "fmp_policy_bench.pt").string();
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
    const float x = static_cast<float>(fmp::uniform01(rng) * 1.2 - 0.6), y = static_cast<float>(fmp::uniform01(rng) * 0.8 + 0.2);
    const float z = i % 4 == 0 ? static_cast<float>(fmp::uniform01(rng) * 0.3) : 0.0f;
    pts.emplace_back(x, y, z);
  }
  return pts;
}

void BM_PolicySample(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
  fmp::policy::setTorchThreads(threads);
  fmp::policy::PolicyQuery q;
  q.start = Eigen::VectorXd::Zero(6);
  q.start << -1.2, -1.2, 1.6, -1.9, -1.57, 0.0;
  q.goal = q.start;
  q.goal[0] = 1.2;
  q.scene_points = sceneCloud();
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
  state.counters["params"] = static_cast<double>(policy().metadata().at("stats").at("parameters").get<int64_t>());
}
// Args: {N candidates, torch threads}
BENCHMARK(BM_PolicySample)->Args({1, 1})->Args({1, 2})->Args({100, 1})->Args({100, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
