// Collision tiers on one core: Bullet vs the sphere model (one lane, 16 lanes) on heldout-v1
// scenes, UR5e and a mesh robot.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "bench_setup.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/sphere_checker.h"

namespace {

const fmp::RobotModel& robot(int which) { return fmp::bench::benchRobot(which); }

const char* const kScenes[] = {"shelf1", "tabletop", "bins"};

/// A heldout-v1 scene (scenes/heldout/<name>.json, scene seed 1).
const std::vector<fmp::Obstacle>& scene(int which) {
  return fmp::bench::heldoutScene(kScenes[which]);
}

/// 4096 configurations: uniform random (`free_only` = 0) or only those Bullet calls free (1),
/// where a checker cannot exit early.
const std::vector<Eigen::VectorXd>& configurations(int robot_id, int scene_id, int free_only) {
  static std::map<std::tuple<int, int, int>, std::vector<Eigen::VectorXd>> cache;
  auto key = std::make_tuple(robot_id, scene_id, free_only);
  auto it = cache.find(key);
  if (it == cache.end()) {
    fmp::CollisionWorld bullet(robot(robot_id));
    bullet.setObstacles(scene(scene_id));
    fmp::Rng rng(42);
    std::vector<Eigen::VectorXd> qs;
    while (qs.size() < 4096) {
      Eigen::VectorXd q = robot(robot_id).randomConfiguration(rng);
      if (!free_only || !bullet.inCollision(q)) qs.push_back(q);
    }
    it = cache.emplace(key, std::move(qs)).first;
  }
  return it->second;
}

void label(benchmark::State& state) {
  state.SetLabel(std::string(robot(static_cast<int>(state.range(0))).name()) + "/" +
                 kScenes[state.range(1)] + (state.range(2) ? "/free" : "/random"));
}

/// One configuration per call: how OMPL's validity checker asks.
template <class Checker>
void singleBench(benchmark::State& state, Checker& checker) {
  const int r = static_cast<int>(state.range(0)), s = static_cast<int>(state.range(1));
  checker.setObstacles(scene(s));
  const auto& qs = configurations(r, s, static_cast<int>(state.range(2)));
  size_t i = 0, hits = 0;
  for (auto _ : state) hits += checker.inCollision(qs[i++ & 4095]);
  state.SetItemsProcessed(state.iterations());
  state.counters["collide"] = static_cast<double>(hits) / static_cast<double>(state.iterations());
  label(state);
}

void BM_Bullet(benchmark::State& state) {
  fmp::CollisionWorld world(robot(static_cast<int>(state.range(0))));
  singleBench(state, world);
}

void BM_SpheresOneLane(benchmark::State& state) {
  fmp::SphereChecker checker(robot(static_cast<int>(state.range(0))));
  singleBench(state, checker);
}

/// 4096 configurations per call in blocks of 16, every flag computed (no early exit across blocks).
void BM_SpheresBatched(benchmark::State& state) {
  const int r = static_cast<int>(state.range(0)), s = static_cast<int>(state.range(1));
  fmp::SphereChecker checker(robot(r));
  checker.setObstacles(scene(s));
  const auto& qs = configurations(r, s, static_cast<int>(state.range(2)));
  Eigen::MatrixXd m(robot(r).dof(), static_cast<Eigen::Index>(qs.size()));
  for (size_t i = 0; i < qs.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = qs[i];
  std::vector<char> flags;
  size_t hits = 0;
  for (auto _ : state) {
    checker.flagConfigurations(m, flags, 0.0, true, false);
    hits += static_cast<size_t>(std::count(flags.begin(), flags.end(), 1));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(qs.size()));
  state.counters["collide"] =
      static_cast<double>(hits) / static_cast<double>(state.iterations() * qs.size());
  state.counters["obstacles_in_reach"] = checker.activeObstacleCount();
  label(state);
}

void args(benchmark::internal::Benchmark* b) {
  for (int r : {0, 1}) {
    for (int s : {0, 1, 2}) {
      for (int f : {0, 1}) b->Args({r, s, f});
    }
  }
}
BENCHMARK(BM_Bullet)->Apply(args);
BENCHMARK(BM_SpheresOneLane)->Apply(args);
BENCHMARK(BM_SpheresBatched)->Apply(args);

/// `--checker spheres` as it was before Bullet was focused: the spheres screen, and a flagged
/// configuration is asked of Bullet for the whole robot against every obstacle.
class WholeRobotConfirm {
 public:
  explicit WholeRobotConfirm(const fmp::RobotModel& robot) : spheres_(robot), bullet_(robot) {}
  void setObstacles(const std::vector<fmp::Obstacle>& obstacles) {
    spheres_.setObstacles(obstacles);
    bullet_.setObstacles(obstacles);
  }
  bool inCollision(const Eigen::VectorXd& q) {
    if (!spheres_.inCollision(q)) return false;
    ++flagged;
    return bullet_.checkBatch({q}).flagged_count > 0;
  }
  int64_t flagged{0};

 private:
  fmp::SphereChecker spheres_;
  fmp::CollisionWorld bullet_;
};

/// ScreenedChecker::inCollision on the mesh robots (range 0), one configuration per call: Bullet
/// confirms flagged configurations for the whole robot (`BM_ScreenedWholeRobot`, before) or
/// only for the pairs the spheres could not clear (`BM_ScreenedFocused`, today).
void BM_ScreenedWholeRobot(benchmark::State& state) {
  WholeRobotConfirm checker(robot(static_cast<int>(state.range(0))));
  singleBench(state, checker);
  state.counters["handed_over"] =
      static_cast<double>(checker.flagged) / static_cast<double>(state.iterations());
}
void BM_ScreenedFocused(benchmark::State& state) {
  fmp::ScreenedChecker checker(robot(static_cast<int>(state.range(0))));
  singleBench(state, checker);
  const fmp::ScreenStats& stats = checker.screenStats();
  state.counters["handed_over"] =
      static_cast<double>(stats.flagged) / static_cast<double>(stats.configurations);
  state.counters["pairs_per_handover"] =
      static_cast<double>(stats.pairs_to_bullet) / static_cast<double>(stats.flagged);
}
void screenedArgs(benchmark::internal::Benchmark* b) {
  for (int r : {1, 2}) {
    for (int s : {0, 1, 2}) {
      for (int f : {0, 1}) b->Args({r, s, f});
    }
  }
}
BENCHMARK(BM_ScreenedWholeRobot)->Apply(screenedArgs);
BENCHMARK(BM_ScreenedFocused)->Apply(screenedArgs);

/// Motion checks at 0.01 rad between consecutive collision-free configurations 0.3 rad apart
/// (per joint at most): how RRT-Connect extends.
template <class Checker>
void segmentBench(benchmark::State& state, Checker& checker) {
  const int r = static_cast<int>(state.range(0)), s = static_cast<int>(state.range(1));
  checker.setObstacles(scene(s));
  const auto& qs = configurations(r, s, 1);
  size_t i = 0, free = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& a = qs[i & 4095];
    const Eigen::VectorXd& b = qs[(i + 1) & 4095];
    const Eigen::VectorXd d = b - a;
    const Eigen::VectorXd end = a + d * (0.3 / std::max(0.3, d.cwiseAbs().maxCoeff()));
    free += checker.segmentFree(a, end, 0.01);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["free"] = static_cast<double>(free) / static_cast<double>(state.iterations());
  state.SetLabel(std::string(robot(r).name()) + "/" + kScenes[s]);
}

void BM_SegmentBullet(benchmark::State& state) {
  fmp::CollisionWorld world(robot(static_cast<int>(state.range(0))));
  segmentBench(state, world);
}
void BM_SegmentSpheres(benchmark::State& state) {
  fmp::SphereChecker checker(robot(static_cast<int>(state.range(0))));
  segmentBench(state, checker);
}
BENCHMARK(BM_SegmentBullet)->Args({0, 0})->Args({0, 1})->Args({1, 0});
BENCHMARK(BM_SegmentSpheres)->Args({0, 0})->Args({0, 1})->Args({1, 0});

/// The optimiser's query: every pair nearer than 6 cm with witnesses and normals.
template <class Checker>
void nearPairsBench(benchmark::State& state, Checker& checker) {
  const int s = static_cast<int>(state.range(0));
  checker.setObstacles(scene(s));
  const auto& qs = configurations(0, s, 1);
  size_t i = 0, pairs = 0;
  for (auto _ : state) pairs += checker.nearPairs(qs[i++ & 4095], 0.06, true).size();
  state.SetItemsProcessed(state.iterations());
  state.counters["pairs"] = static_cast<double>(pairs) / static_cast<double>(state.iterations());
  state.SetLabel(kScenes[s]);
}
void BM_NearPairsBullet(benchmark::State& state) {
  fmp::CollisionWorld world(robot(0));
  nearPairsBench(state, world);
}
void BM_NearPairsSpheres(benchmark::State& state) {
  fmp::SphereChecker checker(robot(0));
  nearPairsBench(state, checker);
}
BENCHMARK(BM_NearPairsBullet)->Arg(0)->Arg(1);
BENCHMARK(BM_NearPairsSpheres)->Arg(0)->Arg(1);

}  // namespace
