// Sphere model and checker: coverage, determinism, config errors, known distances, gradients,
// lanes.
#include "fmp/core/sphere_checker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_model.h"
#include "fmp/core/tessellate.h"
#include "mesh_robot.h"
#include "test_paths.h"

namespace fmp {
namespace {

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

/// A 3-joint arm whose links are STL meshes written through assimp (a noisy cylinder, a box, a
/// cone-like hull), so the mesh path of the fit is exercised on real files.
std::string writeMeshRobot(const std::filesystem::path& dir) {
  Rng rng(5);
  TriangleMesh shoulder = tessellate(Cylinder{0.06, 0.2}, 20);
  for (Eigen::Vector3d& v : shoulder.vertices)
    v += 0.004 * Eigen::Vector3d(uniform01(rng) - 0.5, uniform01(rng) - 0.5, uniform01(rng) - 0.5);
  saveMesh(shoulder, (dir / "shoulder.stl").string(), "stlb");
  saveMesh(tessellate(Box{Eigen::Vector3d(0.35, 0.08, 0.06)}), (dir / "upper.stl").string(),
           "stlb");
  TriangleMesh fore = tessellate(Capsule{0.04, 0.25}, 16);
  for (Eigen::Vector3d& v : fore.vertices) v.x() *= 1.0 + 0.5 * (v.z() + 0.2);  // tapered
  saveMesh(fore, (dir / "fore.stl").string(), "stlb");
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="mesh_arm">
  <link name="base"><collision><geometry><cylinder radius="0.08" length="0.05"/></geometry></collision></link>
  <link name="shoulder"><collision><origin xyz="0 0 0.1"/><geometry><mesh filename="shoulder.stl"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0.175 0 0"/><geometry><mesh filename="upper.stl"/></geometry></collision></link>
  <link name="fore"><collision><origin xyz="0 0 0.15" rpy="0 0 0.3"/><geometry><mesh filename="fore.stl" scale="1 1 1"/></geometry></collision></link>
  <link name="gripper"><collision><origin xyz="0 0 0.02"/><geometry><box size="0.08 0.03 0.04"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="shoulder"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="shoulder"/><child link="upper"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.35 0 0"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="fore"/><child link="gripper"/><origin xyz="0 0 0.3"/></joint>
</robot>
)";
  const std::string path = (dir / "mesh_arm.urdf").string();
  std::ofstream(path) << urdf;
  return path;
}

void expectCovered(const RobotModel& robot, const std::vector<CollisionSphere>& spheres) {
  for (const BodySphereFit& fit : measureSphereFit(robot, spheres, 20000, 11)) {
    EXPECT_GT(fit.spheres, 0) << fit.name;
    EXPECT_LE(fit.covering_error_m, 1e-12)
        << fit.name << ": a surface sample lies outside every sphere";
  }
}

TEST(SphereModel, UR5eSurfaceSamplesLieInsideTheSpheres) {
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  const SphereFitReport report = fitSphereModel(robot);
  expectCovered(robot, report.spheres);
  // Cylinders are covered tightly: no sphere is more than 5 % wider than the widest link radius.
  for (const CollisionSphere& s : report.spheres) EXPECT_LE(s.radius_m, 0.076 * 1.05 + 1e-9);
  for (const BodySphereFit& b : report.bodies) {
    EXPECT_LE(b.spheres, 16) << b.name;
    EXPECT_EQ(b.covering_tolerance_m, 0.0) << b.name << " (primitives are covered exactly)";
  }
}

TEST(SphereModel, MeshRobotSurfaceSamplesLieInsideTheSpheres) {
  test::ScratchDir dir;
  const RobotModel robot = RobotModel::fromUrdfFile(writeMeshRobot(dir.path()));
  const SphereFitReport report = fitSphereModel(robot);
  expectCovered(robot, report.spheres);
  const RobotModel ur5e_mesh =
      RobotModel::fromUrdfFile(test::writeUr5eMeshGripper(dir.path() / "ur5e_mesh", 500));
  expectCovered(ur5e_mesh, fitSphereModel(ur5e_mesh).spheres);
  // Mesh hulls are covered exactly (each bisected triangle inside one sphere), like primitives.
  for (const BodySphereFit& b : report.bodies) EXPECT_EQ(b.covering_tolerance_m, 0.0) << b.name;
  // A tight budget still covers.
  SphereFitSettings few;
  few.max_per_body = 2;
  expectCovered(robot, fitSphereModel(robot, few).spheres);
}

TEST(SphereModel, MeshFitHoldsEveryVertexWithinTheBudget) {
  test::ScratchDir dir;
  const RobotModel robot = RobotModel::fromUrdfFile(writeMeshRobot(dir.path()));
  for (int budget : {16, 5, 2}) {
    SphereFitSettings settings;
    settings.max_per_body = budget;
    const std::vector<CollisionSphere> spheres = fitSphereModel(robot, settings).spheres;
    std::map<int, int> per_body;
    for (const CollisionSphere& s : spheres) ++per_body[s.body];
    for (const auto& [body, count] : per_body) EXPECT_LE(count, budget) << "body " << body;
    expectCovered(robot, spheres);
    // Every mesh vertex (its link is its own body here) lies inside a sphere of its body.
    for (size_t l = 0; l < robot.links().size(); ++l) {
      const Link& link = robot.links()[l];
      for (const PlacedShape& ps : link.collision) {
        const auto* mesh = std::get_if<Mesh>(&ps.shape);
        if (!mesh) continue;
        ASSERT_EQ(link.body, static_cast<int>(l)) << link.name;
        double worst = -1e300;
        for (const Eigen::Vector3d& v : mesh->mesh->vertices) {
          double outside = 1e300;
          for (const CollisionSphere& s : spheres) {
            if (s.body == link.body)
              outside =
                  std::min(outside, (ps.parent_T_shape * v - s.center_body).norm() - s.radius_m);
          }
          worst = std::max(worst, outside);
        }
        EXPECT_LE(worst, 1e-12) << link.name << " with " << budget << " spheres per body";
      }
    }
  }
}

TEST(SphereModel, MeshFitOfALongBoxProtrudesLessThanTheGridFitDid) {
  test::ScratchDir dir;
  const RobotModel robot = RobotModel::fromUrdfFile(writeMeshRobot(dir.path()));
  const SphereFitReport report = fitSphereModel(robot);
  const auto upper = std::find_if(report.bodies.begin(), report.bodies.end(),
                                  [](const BodySphereFit& b) { return b.name == "upper"; });
  ASSERT_NE(upper, report.bodies.end());
  // The 0.35 x 0.08 x 0.06 m box mesh: the principal-axes grid fit with every sphere enlarged
  // by the 2.3 mm sampling tolerance had union volume 2.09 times the box's (excess 1.09, 16
  // spheres); the exact cover with the medial fit beside the grid fit has 1.78 times.
  EXPECT_LE(upper->spheres, 16);
  EXPECT_LT(upper->excess_volume, 0.9);
}

TEST(SphereModel, AShapeIsCoveredAgainstItsWholeBodyNotItsOwnHull) {
  // One link: a 4 cm x 6 cm cylinder mesh (a tool flange) between two wider discs (5 cm x 4 cm
  // cylinder meshes) that its flat ends abut. Scored on its own hull, the cylinder's best cover was
  // one 5 cm sphere, 1 cm wider than it all round, because more spheres along it bulge through
  // its flat ends; those bulges lie in the discs, so scored on the body the cylinder gets
  // several spheres, each at most 4.7 cm.
  test::ScratchDir dir;
  saveMesh(tessellate(Cylinder{0.04, 0.06}, 32), (dir.path() / "tool.stl").string(), "stlb");
  saveMesh(tessellate(Cylinder{0.05, 0.04}, 32), (dir.path() / "plate.stl").string(), "stlb");
  const std::string urdf = (dir.path() / "flange.urdf").string();
  std::ofstream(urdf) << R"(<?xml version="1.0"?>
<robot name="flange">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="tool">
    <collision><origin xyz="0 0 0.02"/><geometry><mesh filename="plate.stl"/></geometry></collision>
    <collision><origin xyz="0 0 0.07"/><geometry><mesh filename="tool.stl"/></geometry></collision>
    <collision><origin xyz="0 0 0.12"/><geometry><mesh filename="plate.stl"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tool"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
)";
  const RobotModel robot = RobotModel::fromUrdfFile(urdf);
  const SphereFitReport report = fitSphereModel(robot);
  expectCovered(robot, report.spheres);
  const int tool = robot.findLink("tool");
  ASSERT_GE(tool, 0);
  int on_cylinder = 0;
  for (const CollisionSphere& s : report.spheres) {
    if (s.body != tool || std::abs(s.center_body.z() - 0.07) > 0.03 ||
        s.center_body.head<2>().norm() > 0.01)
      continue;
    ++on_cylinder;
    EXPECT_LE(s.radius_m, 0.047) << "a sphere on the cylinder's axis at z " << s.center_body.z();
  }
  EXPECT_GE(on_cylinder, 2);
}

TEST(SphereModel, FittingIsDeterministic) {
  test::ScratchDir dir;
  const RobotModel robot = RobotModel::fromUrdfFile(writeMeshRobot(dir.path()));
  const std::vector<CollisionSphere> a = fitSphereModel(robot).spheres,
                                     b = fitSphereModel(robot).spheres;
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].body, b[i].body);
    EXPECT_EQ(a[i].center_body, b[i].center_body);
    EXPECT_EQ(a[i].radius_m, b[i].radius_m);
  }
}

TEST(SphereModel, ConfigRoundTripAndBadSphereFiles) {
  test::ScratchDir dir;
  const std::string urdf = (dir.path() / "ur5e.urdf").string();
  std::filesystem::copy_file(test::ur5eUrdf(), urdf);
  RobotModel robot = RobotModel::fromUrdfFile(urdf);
  const SphereFitReport report = fitSphereModel(robot);
  robot.setCollisionSpheres(report.spheres, report.toJson().dump());
  const std::string config = (dir.path() / "ur5e.fmp.json").string();
  robot.saveConfig(config);
  const RobotModel loaded = RobotModel::fromUrdfFile(urdf);
  ASSERT_EQ(loaded.collisionSpheres().size(), report.spheres.size());
  std::multiset<double> want, got;
  for (const CollisionSphere& s : report.spheres) want.insert(s.radius_m + s.center_body.sum());
  for (const CollisionSphere& s : loaded.collisionSpheres())
    got.insert(s.radius_m + s.center_body.sum());
  EXPECT_EQ(want, got);

  auto rejects = [&](const std::function<void(nlohmann::json&)>& damage,
                     const std::vector<std::string>& words) {
    nlohmann::json j = nlohmann::json::parse(std::ifstream(config));
    damage(j);
    const std::string bad = (dir.path() / "bad.fmp.json").string();
    std::ofstream(bad) << j.dump();
    RobotLoadOptions options;
    options.config_path = bad;
    try {
      RobotModel::fromUrdfFile(urdf, options);
      ADD_FAILURE() << "accepted " << j["collision_spheres"]["bodies"].dump().substr(0, 80);
    } catch (const Error& e) {
      for (const std::string& w : words)
        EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
    }
  };
  rejects([](nlohmann::json& j) { j["collision_spheres"]["bodies"]["forearm_link"][0][3] = -0.02; },
          {"bad.fmp.json", "forearm_link", "radius", "-0.02"});
  rejects(
      [](nlohmann::json& j) {
        j["collision_spheres"]["bodies"]["elbow_pad"] = {{0, 0, 0, 0.1}};
      },
      {"bad.fmp.json", "unknown body 'elbow_pad'"});
  rejects(
      [](nlohmann::json& j) {
        j["collision_spheres"]["bodies"]["tool0"] = {{0, 0, 0, 0.1}};
      },
      {"bad.fmp.json", "tool0", "fixed to body"});
  rejects(
      [](nlohmann::json& j) {
        j["collision_spheres"]["bodies"]["wrist_1_link"][0] = {0, 0, 0.1};
      },
      {"bad.fmp.json", "wrist_1_link/0", "expected [x, y, z, radius]"});
}

// slider_sphere.urdf: a sphere (r = 0.1) at (q0, 0, 0) — its sphere model is itself, so
// distances are exact.
class SliderSpheres : public ::testing::Test {
 protected:
  RobotModel robot_ = RobotModel::fromUrdfFile(test::robotFixture("slider_sphere.urdf"));
  SphereChecker dut_{robot_};
  Eigen::VectorXd q(double slide, double turn = 0.0) { return Eigen::Vector2d(slide, turn); }
};

TEST_F(SliderSpheres, KnownDistancesToEveryPrimitive) {
  dut_.setObstacles(
      {{"wall", Box{Eigen::Vector3d(0.4, 0.4, 0.4)}, at(1.0, 0, 0)}});  // face at x = 0.8
  for (double s : {0.0, 0.3, 0.6}) {
    const SignedDistance d = dut_.sceneDistance(q(s), 10.0);
    ASSERT_FALSE(d.beyond_threshold);
    EXPECT_NEAR(d.distance_m, 0.8 - (s + 0.1), 1e-9) << s;
    EXPECT_NEAR(d.nearest.point_on_link_base.x(), s + 0.1, 1e-9);
    EXPECT_NEAR(d.nearest.point_on_other_base.x(), 0.8, 1e-9);
    EXPECT_NEAR(d.nearest.normal_base.x(), -1.0, 1e-9);
    EXPECT_EQ(robot_.links()[d.nearest.link].name, "carriage");
  }
  EXPECT_NEAR(dut_.sceneDistance(q(0.9), 1.0).distance_m, -0.2,
              1e-9);  // centre 0.1 inside the face
  EXPECT_FALSE(dut_.inCollision(q(0.6999)));
  EXPECT_TRUE(dut_.inCollision(q(0.7001)));

  Eigen::Isometry3d lying = at(0, 0.5, 0);
  lying.linear() =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();  // axis along y
  dut_.setObstacles({{"post", Cylinder{0.05, 0.4}, at(0.5, 0, 0)},
                     {"ball", Sphere{0.2}, at(-1.0, 0, 0)},
                     {"bar", Capsule{0.05, 0.6}, lying}});
  auto pairDistance = [&](double s, int obstacle) {
    for (const Proximity& p : dut_.nearPairs(q(s), 10.0, false)) {
      if (p.obstacle == obstacle && robot_.links()[p.link].name == "carriage") return p.distance_m;
    }
    return 10.0;
  };
  EXPECT_NEAR(pairDistance(0.2, 0), 0.5 - 0.05 - 0.2 - 0.1, 1e-9);  // post side
  EXPECT_NEAR(pairDistance(-0.5, 1), 0.5 - 0.2 - 0.1, 1e-9);        // ball
  EXPECT_NEAR(pairDistance(0.0, 2), 0.2 - 0.05 - 0.1, 1e-9);        // bar: its end at y = 0.2
  EXPECT_TRUE(dut_.inCollision(q(0.36)));
  EXPECT_FALSE(dut_.inCollision(q(0.34)));
}

TEST_F(SliderSpheres, MeshObstacleMatchesTheAnalyticBox) {
  TriangleMesh box = tessellate(Box{Eigen::Vector3d(0.4, 0.4, 0.4)});
  Mesh mesh{std::make_shared<const TriangleMesh>(box), "box.stl"};
  SphereChecker analytic(robot_);
  analytic.setObstacles({{"wall", Box{Eigen::Vector3d(0.4, 0.4, 0.4)}, at(1.0, 0.1, 0)}});
  dut_.setObstacles({{"wall", mesh, at(1.0, 0.1, 0)}});
  for (double s = -0.5; s < 0.8; s += 0.0137) {
    EXPECT_NEAR(dut_.sceneDistance(q(s), 10.0).distance_m,
                analytic.sceneDistance(q(s), 10.0).distance_m, 1e-9)
        << s;
    EXPECT_EQ(dut_.inCollision(q(s)), analytic.inCollision(q(s))) << s;
  }
}

TEST(SphereChecker, GradientsMatchCentralDifferences) {
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  SphereChecker dut(robot);
  Eigen::Isometry3d tilted = at(0.45, 0.1, 0.35);
  tilted.linear() =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  dut.setObstacles({{"box", Box{Eigen::Vector3d(0.3, 0.5, 0.04)}, tilted},
                    {"post", Cylinder{0.05, 0.8}, at(-0.4, 0.3, 0.4)},
                    {"ball", Sphere{0.1}, at(0.1, -0.5, 0.5)}});
  Rng rng(3);
  int pairs = 0, agree = 0;
  const double h = 1e-6;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = robot.randomConfiguration(rng);
    const std::vector<Proximity> near = dut.nearPairs(q, 0.3, true);
    const KinematicsData kin = dut.kinematics();
    for (const Proximity& p : near) {
      Eigen::VectorXd grad =
          pointJacobianBase(robot, kin, p.link, p.point_on_link_base).transpose() * p.normal_base;
      if (p.other_link >= 0)
        grad -= pointJacobianBase(robot, kin, p.other_link, p.point_on_other_base).transpose() *
                p.normal_base;
      auto distance = [&](const Eigen::VectorXd& x) {
        for (const Proximity& o : dut.nearPairs(x, 1.0, true)) {
          if (o.link == p.link && o.obstacle == p.obstacle && o.other_link == p.other_link)
            return o.distance_m;
        }
        return 1.0;
      };
      Eigen::VectorXd fd(robot.dof());
      for (int j = 0; j < robot.dof(); ++j) {
        Eigen::VectorXd a = q, b = q;
        a[j] += h;
        b[j] -= h;
        fd[j] = (distance(a) - distance(b)) / (2 * h);
      }
      ++pairs;
      if ((fd - grad).cwiseAbs().maxCoeff() < 1e-4) ++agree;
    }
  }
  ASSERT_GT(pairs, 100);
  // A pair's nearest sphere can switch inside the ±h stencil (a kink of the min); nothing else.
  EXPECT_GE(agree, pairs * 98 / 100) << agree << " of " << pairs;
}

TEST(SphereChecker, SelfNearPairsAreTheBruteForceSpherePairsWithinTheThreshold) {
  // Every enabled body pair's least sphere-sphere distance, from the model's spheres and FK: the
  // checker's body-level cull may skip work, never a pair.
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  SphereChecker dut(robot);
  const std::vector<CollisionSphere>& spheres = robot.collisionSpheres();
  ASSERT_FALSE(spheres.empty());
  KinematicsData kin(robot);
  Rng rng(12);
  int found = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::VectorXd q = robot.randomConfiguration(rng);
    const double threshold = 0.02 + 0.1 * uniform01(rng);
    forwardKinematicsUnchecked(robot, kin, q);
    std::map<std::pair<int, int>, double> expect;
    for (size_t i = 0; i < spheres.size(); ++i) {
      for (size_t j = 0; j < spheres.size(); ++j) {
        const int a = spheres[i].body, b = spheres[j].body;
        if (a >= b || robot.collisionDisabled(a, b)) continue;
        const double d = (kin.base_T_link[static_cast<size_t>(a)] * spheres[i].center_body -
                          kin.base_T_link[static_cast<size_t>(b)] * spheres[j].center_body)
                             .norm() -
                         spheres[i].radius_m - spheres[j].radius_m;
        if (d >= threshold) continue;
        auto it = expect.find({a, b});
        if (it == expect.end() || d < it->second) expect[{a, b}] = d;
      }
    }
    std::map<std::pair<int, int>, double> got;
    for (const Proximity& p : dut.nearPairs(q, threshold, true)) {
      if (p.other_link >= 0) got[{p.link, p.other_link}] = p.distance_m;
    }
    ASSERT_EQ(got.size(), expect.size()) << "trial " << trial;
    for (const auto& [pair, d] : expect) {
      ASSERT_TRUE(got.count(pair)) << "trial " << trial;
      EXPECT_NEAR(got[pair], d, 1e-12);
    }
    found += static_cast<int>(expect.size());
  }
  EXPECT_GT(found, 20);  // the random configurations do bring bodies near each other
}

TEST(SphereChecker, CoarseToFineOrderVisitsEveryIndexOnceEndFirst) {
  for (int n : {1, 2, 3, 7, 16, 17, 100}) {
    const std::vector<int> order = coarseToFineOrder(n);
    ASSERT_EQ(static_cast<int>(order.size()), n);
    EXPECT_EQ(order.front(), n);
    EXPECT_EQ(std::set<int>(order.begin(), order.end()).size(), static_cast<size_t>(n));
    EXPECT_EQ(*std::min_element(order.begin(), order.end()), 1);
  }
}

TEST(SphereChecker, BatchedLanesEqualTheScalarPathAndBulletNeverSeesAFalseFree) {
  test::ScratchDir dir;
  for (const std::string& urdf : {test::ur5eUrdf(), writeMeshRobot(dir.path()),
                                  test::writeUr5eMeshGripper(dir.path() / "ur5e_mesh")}) {
    const RobotModel robot = RobotModel::fromUrdfFile(urdf);
    SphereChecker dut(robot);
    CollisionWorld bullet(robot);
    Rng rng(9);
    std::vector<Obstacle> scene;
    for (int i = 0; i < 12; ++i) {
      Eigen::Isometry3d pose =
          at(uniform01(rng) * 1.4 - 0.7, uniform01(rng) * 1.4 - 0.7, uniform01(rng) * 0.9);
      pose.linear() =
          Eigen::AngleAxisd(uniform01(rng) * 3,
                            Eigen::Vector3d(uniform01(rng), uniform01(rng), 1).normalized())
              .toRotationMatrix();
      if (pose.translation().head<2>().norm() < 0.2) continue;
      const Shape shapes[] = {
          Box{Eigen::Vector3d(0.3, 0.2, 0.02)}, Cylinder{0.03, 0.3}, Sphere{0.06},
          Capsule{0.04, 0.2},
          Mesh{std::make_shared<const TriangleMesh>(tessellate(Cylinder{0.05, 0.2}, 12)), "m"}};
      scene.push_back({"o" + std::to_string(i), shapes[i % 5], pose});
    }
    dut.setObstacles(scene);
    bullet.setObstacles(scene);
    const int n = 20000;
    Eigen::MatrixXd qs(robot.dof(), n);
    for (int i = 0; i < n; ++i) qs.col(i) = robot.randomConfiguration(rng);
    std::vector<char> batched, scalar;
    dut.flagConfigurations(qs, batched, 0.0, true, false, SphereChecker::kLanes);
    dut.flagConfigurations(qs, scalar, 0.0, true, false, 1);
    EXPECT_EQ(batched, scalar) << urdf;
    int false_free = 0, flagged = 0, bullet_hits = 0;
    for (int i = 0; i < n; ++i) {
      const bool hit = bullet.inCollision(qs.col(i));
      bullet_hits += hit;
      flagged += batched[static_cast<size_t>(i)];
      if (hit && !batched[static_cast<size_t>(i)]) ++false_free;
      if (i % 97 == 0) {
        EXPECT_EQ(dut.inCollision(qs.col(i)), batched[static_cast<size_t>(i)] != 0);
      }
    }
    EXPECT_EQ(false_free, 0) << urdf;
    EXPECT_GT(bullet_hits, n / 20) << "the scene should collide sometimes";
    EXPECT_LT(flagged - bullet_hits, n / 10)
        << urdf << ": false collisions " << flagged - bullet_hits;
  }
}

TEST(ScreenedChecker, AnswersExactlyAsBulletDoes) {
  const RobotModel robot = RobotModel::fromUrdfFile(test::ur5eUrdf());
  ScreenedChecker dut(robot);
  CollisionWorld bullet(robot);
  Rng rng(17);
  std::vector<Obstacle> scene;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Isometry3d pose =
        at(uniform01(rng) * 1.2 - 0.6, uniform01(rng) * 1.2 - 0.6, uniform01(rng) * 0.8);
    if (pose.translation().head<2>().norm() < 0.2) continue;
    scene.push_back(
        {"o" + std::to_string(i),
         i % 2 ? Shape{Box{Eigen::Vector3d(0.3, 0.05, 0.3)}} : Shape{Cylinder{0.04, 0.5}}, pose});
  }
  dut.setObstacles(scene);
  bullet.setObstacles(scene);
  std::unique_ptr<CollisionChecker> clone = dut.cloneChecker();
  int segments_free = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::VectorXd a = robot.randomConfiguration(rng), b = robot.randomConfiguration(rng);
    ASSERT_EQ(dut.inCollision(a), bullet.inCollision(a)) << i;
    ASSERT_EQ(clone->inCollision(b), bullet.inCollision(b)) << i;
    const Eigen::VectorXd near_b = a + (b - a) * 0.2;
    const bool free = bullet.segmentFree(a, near_b, 0.01);
    segments_free += free;
    ASSERT_EQ(dut.segmentFree(a, near_b, 0.01), free) << i;
  }
  EXPECT_GT(segments_free, 20);
  EXPECT_LT(segments_free, 380);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 300; ++i) qs.push_back(robot.randomConfiguration(rng));
  BatchOptions clear;
  clear.clearance_m = 0.03;
  clear.stop_at_first = false;
  const BatchResult got = dut.checkBatch(qs, clear), want = bullet.checkBatch(qs, clear);
  EXPECT_EQ(got.flagged, want.flagged);
  EXPECT_EQ(got.flagged_count, want.flagged_count);
  clear.stop_at_first = true;
  EXPECT_EQ(dut.checkBatch(qs, clear).first_flagged, bullet.checkBatch(qs, clear).first_flagged);
  for (int i = 0; i < 200; ++i) {
    const Eigen::VectorXd& q = qs[static_cast<size_t>(i)];
    EXPECT_EQ(dut.sceneDistance(q, 0.05).distance_m, bullet.sceneDistance(q, 0.05).distance_m) << i;
    EXPECT_EQ(dut.nearPairs(q, 0.05, true).size(), bullet.nearPairs(q, 0.05, true).size()) << i;
  }
  EXPECT_GT(dut.screenStats().distance_queries_to_bullet, 0);
  EXPECT_LT(dut.screenStats().distance_queries_to_bullet, 400)
      << "the spheres should settle the clear configurations";
  EXPECT_GT(dut.screenStats().cleared, 0)
      << "the screen should raise (and Bullet clear) some false collisions";
  EXPECT_LT(dut.screenStats().flagged, dut.screenStats().configurations);
}

}  // namespace
}  // namespace fmp
