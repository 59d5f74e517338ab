// The focused exact tier: Bullet asked only about the pairs the sphere screen could not clear
// gives whole-robot Bullet's verdicts, on a mesh robot in several scene families.
#include <gtest/gtest.h>

#include <cstdio>
#include <set>

#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/core/sphere_model.h"
#include "fmp/core/tessellate.h"
#include "mesh_robot.h"
#include "test_paths.h"

namespace fmp {
namespace {

Eigen::Isometry3d pose(double x, double y, double z, double yaw = 0, double roll = 0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

Obstacle obstacle(const std::string& name, const Shape& shape, const Eigen::Isometry3d& at) {
  Obstacle o;
  o.name = name;
  o.shape = shape;
  o.base_T_shape = at;
  return o;
}

Obstacle box(const std::string& name, const Eigen::Vector3d& size, const Eigen::Isometry3d& at) {
  return obstacle(name, Box{size}, at);
}

/// A table in front of the robot with boxes of random size and yaw on it.
std::vector<Obstacle> clutteredTable(Rng& rng) {
  std::vector<Obstacle> scene{box("table", Eigen::Vector3d(0.8, 1.2, 0.04), pose(0.65, 0, 0.0))};
  for (int i = 0; i < 14; ++i) {
    const Eigen::Vector3d size(0.04 + 0.12 * uniform01(rng), 0.04 + 0.12 * uniform01(rng),
                               0.04 + 0.2 * uniform01(rng));
    scene.push_back(box("item" + std::to_string(i), size,
                        pose(0.3 + 0.65 * uniform01(rng), -0.55 + 1.1 * uniform01(rng),
                             0.02 + size.z() / 2, 3.0 * uniform01(rng))));
  }
  return scene;
}

/// An open shelf (back, sides, four boards) with a few items on the boards.
std::vector<Obstacle> shelf(Rng& rng) {
  std::vector<Obstacle> scene{box("back", Eigen::Vector3d(0.02, 1.0, 1.3), pose(0.8, 0, 0.55)),
                              box("left", Eigen::Vector3d(0.4, 0.02, 1.3), pose(0.6, 0.5, 0.55)),
                              box("right", Eigen::Vector3d(0.4, 0.02, 1.3), pose(0.6, -0.5, 0.55))};
  for (int k = 0; k < 4; ++k) {
    const double z = -0.05 + 0.35 * k;
    scene.push_back(
        box("board" + std::to_string(k), Eigen::Vector3d(0.4, 1.0, 0.02), pose(0.6, 0, z)));
    const Eigen::Vector3d size(0.05 + 0.05 * uniform01(rng), 0.05 + 0.05 * uniform01(rng),
                               0.05 + 0.1 * uniform01(rng));
    scene.push_back(box("on" + std::to_string(k), size,
                        pose(0.5 + 0.2 * uniform01(rng), -0.4 + 0.8 * uniform01(rng),
                             z + 0.01 + size.z() / 2, uniform01(rng))));
  }
  return scene;
}

/// Vertical bars around the robot and horizontal bars across them.
std::vector<Obstacle> cage(Rng& rng) {
  std::vector<Obstacle> scene;
  for (int k = 0; k < 12; ++k) {
    const double a = 2 * M_PI * k / 12 + 0.1 * uniform01(rng);
    const double r = 0.45 + 0.15 * uniform01(rng);
    scene.push_back(obstacle("bar" + std::to_string(k),
                             Cylinder{0.015 + 0.02 * uniform01(rng), 1.6},
                             pose(r * std::cos(a), r * std::sin(a), 0.5)));
  }
  for (int k = 0; k < 6; ++k) {
    const double a = 2 * M_PI * uniform01(rng);
    scene.push_back(obstacle(
        "rail" + std::to_string(k), Cylinder{0.02, 1.2},
        pose(0.55 * std::cos(a), 0.55 * std::sin(a), 0.1 + 0.8 * uniform01(rng), a, M_PI / 2)));
  }
  return scene;
}

/// Concave and convex triangle meshes (BVH meshes for Bullet) beside a floor box: a U-shaped
/// bin, noisy cylinders and a tessellated sphere.
std::vector<Obstacle> meshes(Rng& rng) {
  auto mesh = [](TriangleMesh m) { return std::make_shared<const TriangleMesh>(std::move(m)); };
  TriangleMesh bin = test::uShapeMesh(0.5, 0.4, 0.35, 0.03, 0.03);
  std::vector<Obstacle> scene{box("floor", Eigen::Vector3d(1.0, 1.0, 0.02), pose(0.6, 0, -0.2)),
                              obstacle("bin", Mesh{mesh(bin), "bin"}, pose(0.55, 0.1, -0.19, 0.4)),
                              obstacle("sphere", Mesh{mesh(tessellate(Sphere{0.12}, 16)), "sphere"},
                                       pose(-0.3, 0.45, 0.5))};
  for (int k = 0; k < 4; ++k) {
    const double a = M_PI / 2 + M_PI * uniform01(rng);
    scene.push_back(
        obstacle("post" + std::to_string(k),
                 Mesh{mesh(test::noisyMesh(Cylinder{0.05, 0.8}, static_cast<uint64_t>(k))), "post"},
                 pose(0.6 * std::cos(a), 0.6 * std::sin(a), 0.3, 0, 0.3 * uniform01(rng))));
  }
  return scene;
}

/// The mesh UR5e with its U gripper in convex pieces.
const RobotModel& meshRobot() {
  static test::ScratchDir dir;
  static const RobotModel robot =
      RobotModel::fromUrdfFile(test::writeUr5eMeshGripper(dir.path() / "ur5e", 1000, true));
  return robot;
}

/// Configurations on both sides of Bullet's contact boundary: bisection between a free and a
/// colliding configuration down to 1e-7 rad, where a pair left out by a margin too thin shows.
std::vector<Eigen::VectorXd> boundaryConfigurations(CollisionWorld& bullet, Rng& rng, int pairs) {
  const RobotModel& robot = bullet.robot();
  std::vector<Eigen::VectorXd> out;
  while (static_cast<int>(out.size()) < 2 * pairs) {
    Eigen::VectorXd free = robot.randomConfiguration(rng), hit = robot.randomConfiguration(rng);
    if (bullet.inCollision(free)) std::swap(free, hit);
    if (bullet.inCollision(free) || !bullet.inCollision(hit)) continue;
    hit = free + (hit - free) * 0.25;  // shorter segments: the boundary is a nearby contact
    if (!bullet.inCollision(hit)) continue;
    while ((hit - free).cwiseAbs().maxCoeff() > 1e-7) {
      const Eigen::VectorXd mid = 0.5 * (free + hit);
      (bullet.inCollision(mid) ? hit : free) = mid;
    }
    out.push_back(free);
    out.push_back(hit);
  }
  return out;
}

struct Family {
  const char* name;
  std::vector<Obstacle> (*make)(Rng&);
};
const Family kFamilies[] = {
    {"cluttered table", clutteredTable}, {"shelf", shelf}, {"cage", cage}, {"meshes", meshes}};

/// `random` uniform configurations and `boundary` pairs per family: every focused verdict
/// (scene and self) against whole-robot Bullet's.
void expectBulletVerdicts(int random, int boundary) {
  const RobotModel& robot = meshRobot();
  int64_t total = 0;
  for (const Family& family : kFamilies) {
    Rng rng(1234);
    const std::vector<Obstacle> scene = family.make(rng);
    ScreenedChecker dut(robot);
    CollisionWorld bullet(robot);
    dut.setObstacles(scene);
    bullet.setObstacles(scene);
    std::vector<Eigen::VectorXd> qs = boundaryConfigurations(bullet, rng, boundary);
    for (int i = 0; i < random; ++i) qs.push_back(robot.randomConfiguration(rng));
    int scene_mismatch = 0, self_mismatch = 0, hits = 0;
    for (const Eigen::VectorXd& q : qs) {
      const bool want = bullet.inCollision(q);
      hits += want;
      scene_mismatch += dut.inCollision(q) != want;
      self_mismatch += dut.inSelfCollision(q) != bullet.inSelfCollision(q);
    }
    total += static_cast<int64_t>(qs.size());
    EXPECT_EQ(scene_mismatch, 0) << family.name << ": of " << qs.size();
    EXPECT_EQ(self_mismatch, 0) << family.name << ": of " << qs.size();
    const ScreenStats& stats = dut.screenStats();
    // The family is a real test: collisions, false collisions the focus had to clear, and a
    // focus much smaller than the whole robot.
    EXPECT_GT(hits, static_cast<int>(qs.size()) / 10) << family.name;
    EXPECT_LT(hits, static_cast<int>(qs.size()) * 9 / 10) << family.name;
    EXPECT_GT(stats.cleared, 0) << family.name;
    const double whole_robot_pairs = static_cast<double>(robot.bodies().size() * scene.size());
    EXPECT_LT(static_cast<double>(stats.pairs_to_bullet) / static_cast<double>(stats.flagged),
              whole_robot_pairs / 4)
        << family.name;
    std::printf(
        "%s: %zu configurations, %d in collision, %lld handed to Bullet (%lld cleared), "
        "%.1f pairs each (whole robot: %.0f scene pairs and every self pair)\n",
        family.name, qs.size(), hits, static_cast<long long>(stats.flagged),
        static_cast<long long>(stats.cleared),
        static_cast<double>(stats.pairs_to_bullet) / static_cast<double>(stats.flagged),
        whole_robot_pairs);

    // Batches with clearance (sceneDistance's rule per pair), without self, and motions.
    std::vector<Eigen::VectorXd> batch(qs.end() - 2000, qs.end());
    for (double clearance : {0.0, 0.02}) {
      for (bool self : {true, false}) {
        BatchOptions options;
        options.clearance_m = clearance;
        options.include_self = self;
        options.stop_at_first = false;
        EXPECT_EQ(dut.checkBatch(batch, options).flagged, bullet.checkBatch(batch, options).flagged)
            << family.name << " clearance " << clearance << " self " << self;
      }
    }
    int motion_mismatch = 0;
    for (int i = 0; i + 1 < 600; i += 2) {
      const Eigen::VectorXd& a = batch[static_cast<size_t>(i)];
      const Eigen::VectorXd b = a + (batch[static_cast<size_t>(i + 1)] - a) * 0.1;
      motion_mismatch += dut.segmentFree(a, b, 0.01) != bullet.segmentFree(a, b, 0.01);
    }
    EXPECT_EQ(motion_mismatch, 0) << family.name;
  }
  EXPECT_GE(total, 4 * (random + 2 * boundary));
}

TEST(ScreenedFocus, VerdictsEqualWholeRobotBulletOn100kConfigurations) {
  expectBulletVerdicts(22000, 1500);
}

TEST(ScreenedFocus, CachedSeparatingAxesKeepBulletsVerdictsAlongWalks) {
  // Small steps, as a planner's motion checks make them: the axis GJK last found for a pair
  // settles most later confirmations of it, and every verdict stays whole-robot Bullet's, down
  // to the contact boundary (each walk ends bisected onto it).
  const RobotModel& robot = meshRobot();
  for (const Family& family : kFamilies) {
    Rng rng(77);
    const std::vector<Obstacle> scene = family.make(rng);
    ScreenedChecker dut(robot);
    CollisionWorld bullet(robot);
    dut.setObstacles(scene);
    bullet.setObstacles(scene);
    int mismatch = 0, checked = 0, hits = 0;
    for (int walk = 0; walk < 40; ++walk) {
      Eigen::VectorXd q = robot.randomConfiguration(rng);
      const Eigen::VectorXd dir = robot.randomConfiguration(rng) - q;
      for (int step = 0; step < 300; ++step) {
        q += dir * (0.002 * (0.5 + uniform01(rng)));
        const bool want = bullet.inCollision(q);
        hits += want;
        mismatch += dut.inCollision(q) != want;
        ++checked;
      }
    }
    for (const Eigen::VectorXd& q : boundaryConfigurations(bullet, rng, 300)) {
      mismatch += dut.inCollision(q) != bullet.inCollision(q);
      ++checked;
    }
    EXPECT_EQ(mismatch, 0) << family.name << ": of " << checked;
    EXPECT_GT(hits, 0) << family.name;
    const ScreenStats& stats = dut.screenStats();
    EXPECT_GT(stats.pairs_settled_by_axis, stats.flagged / 4)
        << family.name << ": the cached axes are used";
    std::printf("%s: %d configurations, %lld handed to Bullet, %lld piece pairs settled by axis\n",
                family.name, checked, static_cast<long long>(stats.flagged),
                static_cast<long long>(stats.pairs_settled_by_axis));
  }
}

TEST(ScreenedFocus, InCollisionAmongTestsOnlyTheNamedPairs) {
  const RobotModel& robot = meshRobot();
  CollisionWorld dut(robot);
  const Eigen::VectorXd q = robot.neutralConfiguration();
  Rng rng(3);
  const std::vector<Obstacle> scene = clutteredTable(rng);
  dut.setObstacles(scene);
  // Find a configuration in scene collision and the pairs in contact.
  Eigen::VectorXd hit;
  std::vector<std::pair<int, int>> touching;
  for (int attempt = 0; attempt < 1000 && touching.empty(); ++attempt) {
    hit = robot.randomConfiguration(rng);
    if (!dut.inSceneCollision(hit)) continue;
    for (int body : robot.bodies()) {
      for (int o = 0; o < dut.obstacleCount(); ++o) {
        CollisionFocus one;
        one.scene_pairs = {{body, o}};
        if (dut.inCollisionAmong(hit, one)) touching.emplace_back(body, o);
      }
    }
  }
  ASSERT_FALSE(touching.empty());
  CollisionFocus focus;
  EXPECT_FALSE(dut.inCollisionAmong(hit, focus)) << "an empty focus has nothing to touch";
  const std::set<std::pair<int, int>> touch(touching.begin(), touching.end());
  for (int body : robot.bodies()) {
    for (int o = 0; o < dut.obstacleCount(); ++o) {
      if (!touch.count({body, o})) focus.scene_pairs.emplace_back(body, o);
    }
  }
  EXPECT_FALSE(dut.inCollisionAmong(hit, focus)) << "every pair but the touching ones";
  focus.scene_pairs.push_back(touching.front());
  EXPECT_TRUE(dut.inCollisionAmong(hit, focus));
  EXPECT_TRUE(dut.inCollision(hit));

  CollisionFocus bad;
  bad.scene_pairs = {{robot.bodies().front(), dut.obstacleCount()}};
  EXPECT_THROW(dut.inCollisionAmong(q, bad), Error);
  bad.scene_pairs = {{-1, 0}};
  EXPECT_THROW(dut.inCollisionAmong(q, bad), Error);
  std::vector<Obstacle> held = scene;
  held.push_back(obstacle("held", Box{Eigen::Vector3d(0.05, 0.05, 0.05)}, pose(0, 0, 0.1)));
  held.back().attached_link = "tool0";
  dut.setObstacles(held);
  try {
    dut.inCollisionAmong(q, focus);
    ADD_FAILURE() << "a focus cannot name held bodies";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("held bodies"), std::string::npos) << e.what();
  }
}

TEST(ScreenedFocus, ABodyWithoutSpheresIsAlwaysAskedOfBullet) {
  // The upper arm's spheres dropped: the model cannot speak for it, so whenever the screen hands
  // a configuration over, the upper arm is checked against everything, as the whole robot is.
  const RobotModel& robot = meshRobot();
  const int upper = robot.links()[static_cast<size_t>(robot.findLink("upper_arm_link"))].body;
  std::vector<CollisionSphere> spheres;
  for (const CollisionSphere& s : robotSpheres(robot)) {
    if (s.body != upper) spheres.push_back(s);
  }
  Rng rng(8);
  const std::vector<Obstacle> scene = cage(rng);
  auto spheres_only = std::make_unique<SphereChecker>(robot, spheres);
  SphereChecker& screen = *spheres_only;
  ScreenedChecker dut(std::move(spheres_only), std::make_unique<CollisionWorld>(robot));
  dut.setObstacles(scene);
  CollisionWorld bullet(robot);
  bullet.setObstacles(scene);
  int handed_over = 0, mismatch = 0, upper_hits = 0;
  CollisionFocus focus;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::VectorXd q = robot.randomConfiguration(rng);
    if (!screen.inCollision(q)) continue;
    ++handed_over;
    mismatch += dut.inCollision(q) != bullet.inCollision(q);
    screen.focusAt(q, 0.0, true, true, focus);
    int named = 0;
    for (const auto& [body, o] : focus.scene_pairs) named += body == upper;
    EXPECT_EQ(named, bullet.obstacleCount());
    CollisionFocus upper_only;
    for (int o = 0; o < bullet.obstacleCount(); ++o) upper_only.scene_pairs.emplace_back(upper, o);
    upper_hits += bullet.inCollisionAmong(q, upper_only);
  }
  EXPECT_GT(handed_over, 100);
  EXPECT_GT(upper_hits, 0) << "the upper arm should touch the cage sometimes";
  EXPECT_EQ(mismatch, 0);
}

}  // namespace
}  // namespace fmp
