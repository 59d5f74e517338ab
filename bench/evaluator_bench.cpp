// Best-of-N checker throughput (configurations checked per second) on held-out scenes, with 1 and
// 2 worker threads (each its own collision-world clone, as `fmp eval --workers`).
#include <benchmark/benchmark.h>

#include <mutex>

#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/evaluator/best_of_n.h"
#include "fmp/generator/generate.h"

namespace {

const fmp::RobotModel& ur5e() {
  static const fmp::RobotModel model =
      fmp::RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  return model;
}

/// One held-out scene and N candidate paths (T = 64 steps) around the straight line between two
/// of its problem's configurations: smooth random bends, so some collide and some do not.
struct Workload {
  fmp::CollisionWorld world{ur5e()};
  std::vector<fmp::JointPath> candidates;
  Eigen::Isometry3d goal_pose{Eigen::Isometry3d::Identity()};
  std::string label;
};

const Workload& workload(const std::string& family) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<Workload>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto& w = cache[family];
  if (w) return *w;
  w = std::make_unique<Workload>();
  const fmp::generator::Spec spec =
      fmp::generator::loadSpec(std::string(FMP_SOURCE_DIR) + "/scenes/heldout/" + family + ".json");
  fmp::generator::SceneSettings ss;
  ss.points = 64;
  const auto scene = fmp::generator::assembleScene(spec, 5, ss);
  w->world.setObstacles(scene.scene.obstacles);
  fmp::generator::Rejections rejections;
  fmp::generator::ProblemSettings ps;
  ps.count = 1;
  const auto problems =
      fmp::generator::sampleProblems(spec, scene, ur5e(), w->world, 9, ps, rejections);
  Eigen::VectorXd start = ur5e().neutralConfiguration(), goal = start;
  if (!problems.empty()) {
    start = problems[0].start;
    goal = problems[0].goal;
  }
  fmp::KinematicsData kin(ur5e());
  fmp::forwardKinematics(ur5e(), kin, goal);
  w->goal_pose = fmp::endEffectorPose(ur5e(), kin);
  fmp::Rng rng(17);
  const int steps = 64;
  for (int i = 0; i < 100; ++i) {
    Eigen::VectorXd bend(ur5e().dof());
    for (int j = 0; j < bend.size(); ++j) bend[j] = (fmp::uniform01(rng) * 2 - 1) * 0.6;
    fmp::JointPath p;
    for (int t = 0; t <= steps; ++t) {
      const double s = static_cast<double>(t) / steps;
      Eigen::VectorXd q = start + s * (goal - start) + std::sin(M_PI * s) * bend;
      q = q.cwiseMax(ur5e().lowerLimits()).cwiseMin(ur5e().upperLimits());
      p.push_back(q);
    }
    w->candidates.push_back(std::move(p));
  }
  w->label = family + ", " + std::to_string(scene.scene.obstacles.size()) + " obstacles";
  return *w;
}

/// Every waypoint of every candidate checked (min-cost: no early exit): a fixed workload.
void BM_BestOfNAllCosts(benchmark::State& state, const std::string& family) {
  const Workload& w = workload(family);
  auto world = w.world.clone();
  fmp::evaluator::BestOfNSettings s;
  s.selection = fmp::evaluator::Selection::MinCost;
  int64_t configs = 0;
  for (auto _ : state) {
    const auto r = fmp::evaluator::selectBestOfN(*world, w.candidates, w.goal_pose, s);
    configs += r.configurations_checked;
  }
  state.SetItemsProcessed(configs);
  state.SetLabel(w.label);
}

/// Alg. 3 as fmp-100 runs it: early exit per candidate and at the first valid one.
void BM_BestOfNFirstValid(benchmark::State& state, const std::string& family) {
  const Workload& w = workload(family);
  auto world = w.world.clone();
  fmp::evaluator::BestOfNSettings s;
  int64_t configs = 0, candidates = 0;
  for (auto _ : state) {
    const auto r = fmp::evaluator::selectBestOfN(*world, w.candidates, w.goal_pose, s);
    configs += r.configurations_checked;
    candidates += r.candidates_checked;
  }
  state.SetItemsProcessed(configs);
  state.counters["candidates_checked"] =
      benchmark::Counter(static_cast<double>(candidates) / static_cast<double>(state.iterations()),
                         benchmark::Counter::kAvgThreads);
  state.SetLabel(w.label);
}

BENCHMARK_CAPTURE(BM_BestOfNAllCosts, tabletop, std::string("tabletop"))
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BestOfNAllCosts, shelf2, std::string("shelf2"))
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BestOfNFirstValid, shelf2, std::string("shelf2"))
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
