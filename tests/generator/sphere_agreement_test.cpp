// The sphere tier against Bullet in generated scenes of several families: no false frees, lanes =
// scalar.
#include <gtest/gtest.h>

#include <iostream>

#include "fmp/core/collision_world.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/generator/generate.h"

namespace fmp {
namespace {

TEST(SphereAgreement, NoFalseFreeOnAHundredThousandConfigurationsInGeneratedScenes) {
  const RobotModel robot =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  ASSERT_FALSE(robot.collisionSpheres().empty())
      << "robots/ur5e/ur5e.fmp.json should carry the fitted spheres";
  SphereChecker dut(robot);
  CollisionWorld bullet(robot);
  const std::vector<std::string> specs = {"heldout/shelf1", "heldout/tabletop", "heldout/bins",
                                          "specs/cabinet_open_door", "specs/cubby_grid"};
  int total = 0, false_free = 0, false_collision = 0, bullet_hits = 0;
  for (const std::string& name : specs) {
    const generator::Spec spec =
        generator::loadSpec(std::string(FMP_SOURCE_DIR) + "/scenes/" + name + ".json");
    generator::SceneSettings settings;
    settings.points = 64;
    for (uint64_t seed = 1; seed <= 2; ++seed) {
      const std::vector<Obstacle> obstacles =
          generator::assembleScene(spec, seed, settings).scene.obstacles;
      dut.setObstacles(obstacles);
      bullet.setObstacles(obstacles);
      Rng rng(deriveSeed(seed, {static_cast<uint64_t>(total)}));
      const int n = 10000;
      Eigen::MatrixXd qs(robot.dof(), n);
      for (int i = 0; i < n; ++i) qs.col(i) = robot.randomConfiguration(rng);
      std::vector<char> batched, scalar;
      dut.flagConfigurations(qs, batched, 0.0, true, false, SphereChecker::kLanes);
      dut.flagConfigurations(qs, scalar, 0.0, true, false, 1);
      ASSERT_EQ(batched, scalar) << name << " seed " << seed;
      int family_false = 0;
      for (int i = 0; i < n; ++i) {
        const bool hit = bullet.inCollision(qs.col(i));
        bullet_hits += hit;
        if (hit && !batched[static_cast<size_t>(i)]) ++false_free;
        if (!hit && batched[static_cast<size_t>(i)]) ++family_false;
      }
      false_collision += family_false;
      total += n;
      std::cout << name << " seed " << seed << ": " << obstacles.size()
                << " obstacles, false collisions " << 100.0 * family_false / n
                << " % of configurations\n";
    }
  }
  std::cout << total << " configurations: Bullet collisions " << bullet_hits << ", false free "
            << false_free << ", false collisions " << false_collision << " ("
            << 100.0 * false_collision / total << " %)\n";
  EXPECT_GE(total, 100000);
  EXPECT_EQ(false_free, 0);
  EXPECT_GT(bullet_hits, total / 20);
  EXPECT_LT(false_collision, total / 20) << "the UR5e model should stay tight";
}

}  // namespace
}  // namespace fmp
