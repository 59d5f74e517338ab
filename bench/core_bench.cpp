// Core throughput: UR5e FK, full collision checks and 5 cm distance queries vs 20 boxes.
#include <benchmark/benchmark.h>

#include <cmath>

#include "fmp/core/collision_world.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"

namespace {

const fmp::RobotModel& ur5e() {
  static const fmp::RobotModel model =
      fmp::RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  return model;
}

std::vector<Eigen::VectorXd> configurations(int n, uint64_t seed) {
  fmp::Rng rng(seed);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < n; ++i) qs.push_back(ur5e().randomConfiguration(rng));
  return qs;
}

/// 20 boxes (5-25 cm edges) scattered in the UR5e workspace, clear of the base.
std::vector<fmp::Obstacle> twentyBoxes() {
  fmp::Rng rng(2024);
  std::vector<fmp::Obstacle> scene;
  while (scene.size() < 20) {
    const double x = fmp::uniform01(rng) * 1.8 - 0.9, y = fmp::uniform01(rng) * 1.8 - 0.9;
    const double z = fmp::uniform01(rng) * 1.2 - 0.1;
    if (std::hypot(x, y) < 0.25) continue;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(x, y, z);
    pose.linear() =
        Eigen::AngleAxisd(fmp::uniform01(rng) * M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d size(0.05 + 0.2 * fmp::uniform01(rng), 0.05 + 0.2 * fmp::uniform01(rng),
                               0.05 + 0.2 * fmp::uniform01(rng));
    scene.push_back({"box" + std::to_string(scene.size()), fmp::Box{size}, pose});
  }
  return scene;
}

void BM_ForwardKinematicsAllLinks(benchmark::State& state) {
  const auto qs = configurations(1024, 1);
  fmp::KinematicsData data(ur5e());
  size_t i = 0;
  for (auto _ : state) {
    fmp::forwardKinematics(ur5e(), data, qs[i++ & 1023]);
    benchmark::DoNotOptimize(data.base_T_link.back());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardKinematicsAllLinks);

void BM_CollisionCheckSceneAndSelf(benchmark::State& state) {
  fmp::CollisionWorld world(ur5e());
  world.setObstacles(twentyBoxes());
  const auto qs = configurations(1024, 2);
  size_t i = 0, hits = 0;
  for (auto _ : state) hits += world.inCollision(qs[i++ & 1023]);
  state.SetItemsProcessed(state.iterations());
  state.counters["colliding_share"] =
      static_cast<double>(hits) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CollisionCheckSceneAndSelf);

void BM_SceneDistance5cm(benchmark::State& state) {
  fmp::CollisionWorld world(ur5e());
  world.setObstacles(twentyBoxes());
  const auto qs = configurations(1024, 3);
  size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(world.sceneDistance(qs[i++ & 1023], 0.05).distance_m);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SceneDistance5cm);

void BM_LinkProximities5cm(benchmark::State& state) {
  fmp::CollisionWorld world(ur5e());
  world.setObstacles(twentyBoxes());
  const auto qs = configurations(1024, 4);
  size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(world.linkProximities(qs[i++ & 1023], 0.05, true).size());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LinkProximities5cm);

}  // namespace
