// The sphere model's false collisions on a robot's own scenes: the share of Bullet-free random
// configurations the spheres flag (each costs a Bullet call), for fits of several sizes; the
// false self collisions by body pair and by Bullet's self distance.
//
// Usage: sphere_fit_quality DB [CONFIGS_PER_SCENE=2000] [MAX_PER_BODY[:MESH_SPACING_M]...]
// DB: a shard, suite or imported set; its first robots row is the robot (URDF text and config),
// every scene of it is a scene. Without MAX_PER_BODY: the stored model (else the default fit),
// then fits of 16 and 32 spheres per body.
#include <algorithm>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>

#include "fmp/core/collision_world.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/core/sphere_model.h"
#include "fmp/db/database.h"
#include "fmp/generator/scene_store.h"

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::cout << "usage: sphere_fit_quality DB [CONFIGS_PER_SCENE=2000] "
                 "[MAX_PER_BODY[:MESH_SPACING_M]...]\n";
    return argc < 2 ? 2 : 0;
  }
  try {
    fmp::db::Database db = fmp::db::Database::open(argv[1], fmp::db::OpenMode::ReadOnly);
    const int per_scene = argc > 2 ? std::atoi(argv[2]) : 2000;
    const std::optional<int64_t> robot_id = fmp::generator::soleRobotId(db);
    const fmp::RobotModel robot =
        robot_id
            ? fmp::generator::loadStoredRobot(db, *robot_id)
            : fmp::RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
    std::vector<std::pair<int, double>> budgets;  // (max per body, mesh spacing; 0 = default)
    for (int i = 3; i < argc; ++i) {
      const std::string a = argv[i];
      const size_t colon = a.find(':');
      budgets.emplace_back(std::atoi(a.substr(0, colon).c_str()),
                           colon == std::string::npos ? 0.0 : std::atof(a.c_str() + colon + 1));
    }
    if (budgets.empty()) budgets = {{0, 0.0}, {16, 0.0}, {32, 0.0}};
    std::vector<int64_t> scenes;
    {
      fmp::db::Statement st = db.prepare("SELECT id FROM scenes ORDER BY id");
      while (st.step()) scenes.push_back(st.columnInt64(0));
    }
    std::cout << robot.name() << ": " << scenes.size() << " scenes x " << per_scene
              << " random configurations\n";
    for (const auto& [budget, spacing] : budgets) {
      fmp::SphereFitSettings fit;
      if (budget > 0) fit.max_per_body = budget;
      if (spacing > 0) fit.mesh_sample_spacing_m = spacing;
      const std::vector<fmp::CollisionSphere> spheres =
          budget > 0 ? fmp::fitSphereModel(robot, fit).spheres : fmp::robotSpheres(robot);
      fmp::SphereChecker screen(robot, spheres);
      fmp::CollisionWorld bullet(robot);
      int64_t free = 0, false_collisions = 0, false_self = 0, missed = 0;
      // False self collisions: by the body pairs the spheres could not clear, and by how far
      // apart Bullet finds the robot's own pieces (what a tighter fit would have to resolve).
      std::map<std::string, int64_t> by_pair;
      const double gap_edges_m[] = {0.002, 0.005, 0.01, 0.02};
      int64_t by_gap[5] = {0, 0, 0, 0, 0};
      fmp::CollisionFocus focus;
      for (int64_t id : scenes) {
        const fmp::generator::Scene scene = fmp::generator::loadScene(db, id);
        screen.setObstacles(scene.obstacles);
        bullet.setObstacles(scene.obstacles);
        fmp::Rng rng(fmp::deriveSeed(7, {static_cast<uint64_t>(id)}));
        for (int i = 0; i < per_scene; ++i) {
          const Eigen::VectorXd q = robot.randomConfiguration(rng);
          const bool hit = bullet.inCollision(q), flagged = screen.inCollision(q);
          free += !hit;
          false_collisions += !hit && flagged;
          missed += hit && !flagged;
          if (hit || !flagged || !screen.inSelfCollision(q)) continue;
          ++false_self;
          screen.focusAt(q, 0.0, false, true, focus);
          for (const auto& [a, b] : focus.self_pairs) {
            ++by_pair[robot.links()[static_cast<size_t>(a)].name + " / " +
                      robot.links()[static_cast<size_t>(b)].name];
          }
          const double gap = bullet.selfDistance(q, 0.05).distance_m;
          int bin = 0;
          while (bin < 4 && gap >= gap_edges_m[bin]) ++bin;
          ++by_gap[bin];
        }
      }
      std::cout << "  "
                << (budget > 0 ? "fit, max " + std::to_string(budget) + " per body, mesh spacing " +
                                     std::to_string(fit.mesh_sample_spacing_m * 1e3) + " mm"
                               : std::string("stored (or default) model"))
                << ": " << spheres.size() << " spheres, false collisions " << std::fixed
                << std::setprecision(2)
                << 100.0 * static_cast<double>(false_collisions) /
                       static_cast<double>(std::max<int64_t>(free, 1))
                << " % of " << free << " free configurations ("
                << 100.0 * static_cast<double>(false_self) /
                       static_cast<double>(std::max<int64_t>(free, 1))
                << " % self), missed collisions " << missed << std::defaultfloat << "\n";
      if (false_self > 0) {
        std::cout << "    false self collisions by Bullet's self distance: < 2 mm " << by_gap[0]
                  << ", 2-5 mm " << by_gap[1] << ", 5-10 mm " << by_gap[2] << ", 10-20 mm "
                  << by_gap[3] << ", >= 20 mm " << by_gap[4] << "\n";
        std::vector<std::pair<int64_t, std::string>> pairs;
        for (const auto& [name, n] : by_pair) pairs.emplace_back(n, name);
        std::sort(pairs.rbegin(), pairs.rend());
        for (size_t i = 0; i < std::min<size_t>(pairs.size(), 6); ++i)
          std::cout << "    " << pairs[i].second << ": " << pairs[i].first << "\n";
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "sphere_fit_quality: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
