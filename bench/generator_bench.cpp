// Generator throughput on one core: scene assembly (CGAL meshes, placement, point cloud) and
// problem sampling (IK + collision checks) for a tabletop and a shelf family.
#include <benchmark/benchmark.h>

#include "fmp/generator/generate.h"

namespace {

const fmp::RobotModel& ur5e() {
  static const fmp::RobotModel model =
      fmp::RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  return model;
}

const std::vector<std::string> kSpecs = {"scenes/specs/tabletop_clutter.json",
                                         "scenes/specs/shelf_wide.json"};

void BM_AssembleScene(benchmark::State& state) {
  const fmp::generator::Spec spec = fmp::generator::loadSpec(
      std::string(FMP_SOURCE_DIR) + "/" + kSpecs[static_cast<size_t>(state.range(0))]);
  state.SetLabel(spec.name);
  fmp::generator::SceneSettings settings;
  uint64_t seed = 1;
  size_t triangles = 0, primitives = 0;
  for (auto _ : state) {
    const auto scene = fmp::generator::assembleScene(spec, seed++, settings);
    triangles += scene.scene.mesh.faces.size();
    primitives += scene.scene.obstacles.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["triangles"] =
      static_cast<double>(triangles) / static_cast<double>(state.iterations());
  state.counters["primitives"] =
      static_cast<double>(primitives) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_AssembleScene)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_SampleProblems(benchmark::State& state) {
  const fmp::generator::Spec spec = fmp::generator::loadSpec(
      std::string(FMP_SOURCE_DIR) + "/" + kSpecs[static_cast<size_t>(state.range(0))]);
  state.SetLabel(spec.name);
  fmp::generator::SceneSettings settings;
  settings.points = 64;
  const auto scene = fmp::generator::assembleScene(spec, 3, settings);
  fmp::CollisionWorld world(ur5e());
  fmp::generator::ProblemSettings ps;
  ps.count = 10;
  uint64_t seed = 1;
  size_t problems = 0;
  for (auto _ : state) {
    fmp::generator::Rejections rejections;
    problems +=
        fmp::generator::sampleProblems(spec, scene, ur5e(), world, seed++, ps, rejections).size();
  }
  state.counters["problems_per_s"] =
      benchmark::Counter(static_cast<double>(problems), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SampleProblems)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
