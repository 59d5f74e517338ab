// RRT-Connect on the screened checker (`--checker spheres`), one core: the whole planPath
// (OMPL setup, planning, no shortcutting, as fmp eval's rrtc) on seeded start/goal pairs of a
// heldout-v1 scene, with the checker's counters, so a profile of this binary is a profile of
// planning alone (`perf record build/bench/planner_bench`).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/expert/planner.h"
#include "fmp/generator/generate.h"
#include "mesh_robot.h"

namespace {

/// 0: fmp's UR5e (cylinders); 1: the UR5e with STL links and a one-piece U gripper (convex
/// pieces), as collision_bench builds it.
const fmp::RobotModel& robot(int which) {
  static const fmp::RobotModel ur5e =
      fmp::RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  if (which == 0) return ur5e;
  static const fmp::RobotModel mesh = [] {
    const auto dir = std::filesystem::temp_directory_path() / "fmp_bench_ur5e_u_gripper";
    return fmp::RobotModel::fromUrdfFile(fmp::test::writeUr5eMeshGripper(dir, 4000, true));
  }();
  return mesh;
}

const char* const kScenes[] = {"tabletop", "shelf1", "bins"};

std::vector<fmp::Obstacle> scene(int which) {
  const auto spec = fmp::generator::loadSpec(std::string(FMP_SOURCE_DIR) + "/scenes/heldout/" +
                                             kScenes[which] + ".json");
  fmp::generator::SceneSettings settings;
  settings.points = 64;
  return fmp::generator::assembleScene(spec, 1, settings).scene.obstacles;
}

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
  fmp::ScreenedChecker checker(robot(static_cast<int>(state.range(1))));
  checker.setObstacles(scene(static_cast<int>(state.range(0))));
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
}
BENCHMARK(BM_RrtConnectScreened)->ArgsProduct({{0, 1, 2}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace
