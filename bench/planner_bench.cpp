// RRT-Connect on the screened checker (`--checker spheres`), one core: the whole planPath
// (OMPL setup, planning, no shortcutting, as fmp eval's rrtc) on seeded start/goal pairs of a
// heldout-v1 scene, with the checker's counters, so a profile of this binary is a profile of
// planning alone (`perf record build/bench/planner_bench`).
#include <benchmark/benchmark.h>

#include <string>

#include "bench_setup.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/expert/planner.h"

namespace {

const char* const kScenes[] = {"tabletop", "shelf1", "bins"};

/// 32 seeded pairs of free configurations.
std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> pairs(fmp::CollisionChecker& checker) {
  const fmp::RobotModel& r = checker.robot();
  fmp::Rng rng(7);
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> out;
  auto freeConfiguration = [&] {
    for (;;) {
      Eigen::VectorXd q = r.randomConfiguration(rng);
      if (!checker.inCollision(q)) return q;
    }
  };
  while (out.size() < 32) out.push_back({freeConfiguration(), freeConfiguration()});
  return out;
}

void BM_RrtConnectScreened(benchmark::State& state) {
  fmp::expert::seedOmpl(1);  // OMPL logs warnings only, as in fmp eval (no per-plan lines)
  // fmp's UR5e or the mesh U-gripper robot (fmp::bench::benchRobot 0 or 2).
  fmp::ScreenedChecker checker(fmp::bench::benchRobot(state.range(1) ? 2 : 0));
  checker.setObstacles(fmp::bench::heldoutScene(kScenes[state.range(0)]));
  const auto problems = pairs(checker);
  fmp::expert::PlannerSettings s;
  s.planner = "rrtc";
  s.time_limit_s = 5.0;
  s.shortcut_iterations = 0;
  size_t i = 0;
  int64_t solved = 0, plans = 0;
  const fmp::ScreenStats before = checker.screenStats();
  for (auto _ : state) {
    const auto& [a, b] = problems[i++ % problems.size()];
    s.seed = i;
    const fmp::expert::PlanResult r = fmp::expert::planPath(checker, a, b, s);
    solved += r.status == fmp::expert::PlanStatus::Solved;
    ++plans;
  }
  const fmp::ScreenStats& after = checker.screenStats();
  state.SetLabel(std::string(kScenes[state.range(0)]) + (state.range(1) ? " mesh" : " ur5e"));
  state.counters["solved"] = static_cast<double>(solved) / static_cast<double>(plans);
  state.counters["checks/plan"] =
      static_cast<double>(after.configurations - before.configurations) / plans;
  state.counters["to_bullet/plan"] = static_cast<double>(after.flagged - before.flagged) / plans;
  // Of those, the ones Bullet found free: the sphere model's false collisions.
  state.counters["cleared/plan"] = static_cast<double>(after.cleared - before.cleared) / plans;
  state.counters["pairs/plan"] =
      static_cast<double>(after.pairs_to_bullet - before.pairs_to_bullet) / plans;
  state.counters["by_axis/plan"] =
      static_cast<double>(after.pairs_settled_by_axis - before.pairs_settled_by_axis) / plans;
}
BENCHMARK(BM_RrtConnectScreened)->ArgsProduct({{0, 1, 2}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace
