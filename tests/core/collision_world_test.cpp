// Collision world against analytic answers: distances, witness points, penetration, self collision.
#include "fmp/core/collision_world.h"

#include <gtest/gtest.h>

#include <map>
#include <thread>

#include "fmp/core/error.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"
#include "test_paths.h"

namespace fmp {
namespace {

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

Obstacle box(const std::string& name, const Eigen::Vector3d& size, const Eigen::Isometry3d& pose) {
  return Obstacle{name, Box{size}, pose};
}

// slider_sphere.urdf: a sphere of radius 0.1 at (q0, 0, 0); an arm box 0.2 x 0.1 x 0.1 centred
// at (q0 + 0.5 cos q1, 0.5 sin q1, 1).
class SliderSphere : public ::testing::Test {
 protected:
  RobotModel robot_ = RobotModel::fromUrdfFile(test::robotFixture("slider_sphere.urdf"));
  CollisionWorld dut_{robot_};
  Eigen::VectorXd q(double slide, double turn = 0.0) { return Eigen::Vector2d(slide, turn); }
};

TEST_F(SliderSphere, SphereToBoxDistanceWitnessesAndNormal) {
  dut_.addObstacle(box("wall", Eigen::Vector3d(0.4, 0.4, 0.4), at(1.0, 0, 0)));  // face at x = 0.8
  for (double s : {0.0, 0.3, 0.6}) {  // the arm box (at height 1) stays farther
    const SignedDistance d = dut_.sceneDistance(q(s), 10.0);
    ASSERT_FALSE(d.beyond_threshold);
    EXPECT_NEAR(d.distance_m, 0.8 - (s + 0.1), 1e-9) << s;
    EXPECT_NEAR(d.nearest.point_on_link_base.x(), s + 0.1, 1e-9);
    EXPECT_NEAR(d.nearest.point_on_other_base.x(), 0.8, 1e-9);
    EXPECT_NEAR(d.nearest.normal_base.x(), -1.0, 1e-9);
    EXPECT_EQ(d.nearest.obstacle, 0);
    EXPECT_EQ(robot_.links()[d.nearest.link].name, "carriage");
  }
}

TEST_F(SliderSphere, PenetrationDepthIsNegative) {
  dut_.addObstacle(box("wall", Eigen::Vector3d(0.4, 0.4, 0.4), at(1.0, 0, 0)));
  const SignedDistance shallow = dut_.sceneDistance(q(0.75), 1.0);  // sphere spans 0.65..0.85
  EXPECT_NEAR(shallow.distance_m, -0.05, 1e-9);
  EXPECT_NEAR(shallow.nearest.normal_base.x(), -1.0, 1e-9);     // push the sphere back out
  const SignedDistance deep = dut_.sceneDistance(q(0.9), 1.0);  // centre inside, 0.1 from the face
  EXPECT_NEAR(deep.distance_m, -0.2, 1e-9);
  EXPECT_TRUE(dut_.inSceneCollision(q(0.75)));
  EXPECT_TRUE(dut_.inSceneCollision(q(0.9)));
  EXPECT_FALSE(dut_.inSceneCollision(q(0.69)));
}

TEST_F(SliderSphere, JustTouchingIsDecidedWithinMicrons) {
  dut_.addObstacle(box("wall", Eigen::Vector3d(0.4, 0.4, 0.4), at(1.0, 0, 0)));
  EXPECT_FALSE(dut_.inCollision(q(0.7 - 1e-6)));
  EXPECT_TRUE(dut_.inCollision(q(0.7 + 1e-6)));
}

TEST_F(SliderSphere, ThresholdReportsBeyond) {
  dut_.addObstacle(box("wall", Eigen::Vector3d(0.4, 0.4, 0.4), at(1.0, 0, 0)));
  const SignedDistance far = dut_.sceneDistance(q(0.0), 0.05);  // true distance 0.7
  EXPECT_TRUE(far.beyond_threshold);
  EXPECT_DOUBLE_EQ(far.distance_m, 0.05);
  const SignedDistance near = dut_.sceneDistance(q(0.68), 0.05);  // true distance 0.02
  EXPECT_FALSE(near.beyond_threshold);
  EXPECT_NEAR(near.distance_m, 0.02, 1e-9);
}

TEST_F(SliderSphere, OtherPrimitivesAndMeshes) {
  // Sphere r = 0.2 at x = 1: distance = 1 - s - 0.3.
  dut_.addObstacle(Obstacle{"ball", Sphere{0.2}, at(1.0, 0, 0)});
  EXPECT_NEAR(dut_.sceneDistance(q(0.2), 1.0).distance_m, 0.5, 1e-9);
  dut_.clearObstacles();
  // Vertical cylinder r = 0.1 at x = 1: distance = 0.9 - s - 0.1.
  dut_.addObstacle(Obstacle{"post", Cylinder{0.1, 0.5}, at(1.0, 0, 0)});
  EXPECT_NEAR(dut_.sceneDistance(q(0.2), 1.0).distance_m, 0.6, 1e-9);
  dut_.clearObstacles();
  // Capsule along z, r = 0.05, segment 0.4, at x = -1: distance = s + 1 - 0.05 - 0.1.
  dut_.addObstacle(Obstacle{"rod", Capsule{0.05, 0.4}, at(-1.0, 0, 0)});
  EXPECT_NEAR(dut_.sceneDistance(q(0.2), 2.0).distance_m, 1.05, 1e-9);
  dut_.clearObstacles();
  // A cube as a concave triangle mesh behaves like the box for a sphere outside it.
  auto mesh = std::make_shared<TriangleMesh>();
  for (int i = 0; i < 8; ++i)
    mesh->vertices.emplace_back(i & 1 ? 0.2 : -0.2, i & 2 ? 0.2 : -0.2, i & 4 ? 0.2 : -0.2);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) mesh->faces.emplace_back(t[0], t[1], t[2]);
  dut_.addObstacle(Obstacle{"crate", Mesh{mesh, "cube"}, at(1.0, 0, 0)});
  EXPECT_NEAR(dut_.sceneDistance(q(0.3), 1.0).distance_m, 0.4, 1e-9);
  EXPECT_TRUE(dut_.inCollision(q(0.75)));
  EXPECT_FALSE(dut_.inCollision(q(0.65)));
}

TEST_F(SliderSphere, RotatedArmBoxAgainstObstacle) {
  // Arm box (0.2 x 0.1 x 0.1) at height 1; with turn = pi/2 its centre is at (s, 0.5, 1) and its
  // long side runs along y, so its far face is at y = 0.6.
  dut_.addObstacle(box("shelf", Eigen::Vector3d(2, 0.1, 2), at(0, 0.75, 1)));  // face at y = 0.7
  const std::vector<Proximity> p = dut_.linkProximities(q(0.0, M_PI / 2), 0.5);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(robot_.links()[p[0].link].name, "arm");
  EXPECT_NEAR(p[0].distance_m, 0.1, 1e-9);
  EXPECT_NEAR(p[0].normal_base.y(), -1.0, 1e-9);
}

TEST_F(SliderSphere, NearPairsListEveryObstacleWithinTheThreshold) {
  dut_.addObstacle(
      box("wall", Eigen::Vector3d(0.4, 0.4, 0.4), at(1.0, 0, 0)));  // 0.7 from the sphere at s = 0
  dut_.addObstacle(Obstacle{"ball", Sphere{0.1}, at(-0.5, 0, 0)});  // 0.3 from it
  dut_.addObstacle(Obstacle{"far", Sphere{0.1}, at(0, 5, 0)});      // beyond
  const std::vector<Proximity> pairs = dut_.nearPairs(q(0.0), 1.0, false);
  std::map<int, double> carriage;  // obstacle -> distance of the sphere link
  for (const Proximity& p : pairs) {
    if (robot_.links()[p.link].name == "carriage") carriage[p.obstacle] = p.distance_m;
  }
  ASSERT_EQ(carriage.size(), 2u);
  EXPECT_NEAR(carriage.at(0), 0.7, 1e-9);
  EXPECT_NEAR(carriage.at(1), 0.3, 1e-9);
  // linkProximities keeps only the nearest per link.
  const std::vector<Proximity> nearest = dut_.linkProximities(q(0.0), 1.0);
  for (const Proximity& p : nearest) {
    if (robot_.links()[p.link].name == "carriage") {
      EXPECT_EQ(p.obstacle, 1);
    }
  }
}

TEST_F(SliderSphere, DegenerateObstacleIsNamed) {
  try {
    dut_.addObstacle(box("flat", Eigen::Vector3d(0.4, 0.0, 0.4), at(0, 0, 0)));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle 'flat' (box): box size must be > 0"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(SliderSphere, BatchStopsAtFirstCollision) {
  dut_.addObstacle(box("wall", Eigen::Vector3d(0.4, 0.4, 0.4), at(1.0, 0, 0)));
  std::vector<Eigen::VectorXd> path;
  for (int i = 0; i <= 10; ++i) path.push_back(q(0.1 * i + 0.05));  // collides from s > 0.7
  const BatchResult first = dut_.checkBatch(path);
  EXPECT_EQ(first.first_flagged, 7);
  EXPECT_EQ(first.checked, 8);
  BatchOptions all;
  all.stop_at_first = false;
  const BatchResult every = dut_.checkBatch(path, all);
  EXPECT_EQ(every.checked, 11);
  EXPECT_EQ(every.flagged_count, 4);
  BatchOptions clearance;
  clearance.clearance_m = 0.25;  // flags s > 0.45: 0.55 ... 1.05
  clearance.stop_at_first = false;
  EXPECT_EQ(dut_.checkBatch(path, clearance).flagged_count, 6);
}

class Ur5eCollision : public ::testing::Test {
 protected:
  RobotModel robot_ = RobotModel::fromUrdfFile(test::ur5eUrdf());
  CollisionWorld dut_{robot_};
  static Eigen::VectorXd home() {
    Eigen::VectorXd q(6);
    q << 0, -M_PI / 2, 0, -M_PI / 2, 0, 0;
    return q;
  }
};

TEST_F(Ur5eCollision, KnownFreeConfiguration) {
  EXPECT_FALSE(dut_.inCollision(home()));
  EXPECT_FALSE(dut_.inCollision(robot_.neutralConfiguration()));
}

TEST_F(Ur5eCollision, AnAllowedLinkMayTouchItsObstacleAndNoOtherLinkMay) {
  // A mount plate through the base cylinder (z 0 ... 9 cm), well below the shoulder.
  Obstacle plate{"mount", Box{Eigen::Vector3d(0.3, 0.3, 0.02)},
                 Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.02))};
  dut_.setObstacles({plate});
  EXPECT_TRUE(dut_.inCollision(home()));
  plate.allowed_links = {"base_link"};
  dut_.setObstacles({plate});
  EXPECT_FALSE(dut_.inCollision(home()));
  EXPECT_TRUE(dut_.nearPairs(home(), 0.0, false).empty());
  EXPECT_EQ(dut_.clone()->inCollision(home()), false);
  // The same allowance does not cover another link: the plate raised into the shoulder collides.
  plate.base_T_shape = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.12));
  dut_.setObstacles({plate});
  EXPECT_TRUE(dut_.inCollision(home()));
  plate.allowed_links = {"no_such_link"};
  try {
    dut_.setObstacles({plate});
    FAIL() << "an unknown allowed link was taken";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "obstacle 'mount': allowed link 'no_such_link' is not a link of robot 'ur5e'");
  }
}

TEST_F(Ur5eCollision, AHeldBodyMovesWithItsLinkMeetsTheSceneAndTheRestOfTheRobot) {
  KinematicsData kin(robot_);
  forwardKinematics(robot_, kin, home());
  const Eigen::Isometry3d tool = kin.base_T_link[static_cast<size_t>(robot_.linkIndex("tool0"))];
  // A 4 cm cube 12 cm out along tool z: beyond the tool volume (6 cm), so only a held body reaches
  // it.
  const Obstacle target{"target", Box{Eigen::Vector3d(0.04, 0.04, 0.04)},
                        tool * Eigen::Translation3d(0, 0, 0.12)};
  Obstacle held{"held", Box{Eigen::Vector3d(0.05, 0.05, 0.05)},
                Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.1))};
  held.attached_link = "tool0";
  dut_.setObstacles({target});
  EXPECT_FALSE(dut_.inCollision(home()));
  dut_.setObstacles({target, held});
  EXPECT_EQ(dut_.obstacleCount(), 1);
  EXPECT_EQ(dut_.attachedCount(), 1);
  EXPECT_TRUE(dut_.inSceneCollision(home()));
  EXPECT_FALSE(dut_.inSelfCollision(home()));  // its own link (tool0's body) may touch it
  // It moves with the link: with the wrist turned the other way it leaves the target.
  Eigen::VectorXd away = home();
  away[0] += 1.0;
  EXPECT_FALSE(dut_.inCollision(away));
  // The screened checker answers such a scene with Bullet alone, so it sees the held body too.
  ScreenedChecker screened(robot_);
  screened.setObstacles({target, held});
  EXPECT_TRUE(screened.inCollision(home()));
  EXPECT_FALSE(screened.inCollision(away));
  EXPECT_TRUE(screened.cloneChecker()->inCollision(home()));
  SphereChecker spheres(robot_);
  EXPECT_THROW(spheres.setObstacles({held}), Error);
  // A held bar long enough to reach back to the forearm collides with the robot itself,
  // unless the forearm is one of its touch links.
  Obstacle bar{"bar", Box{Eigen::Vector3d(0.03, 0.03, 1.2)}, Eigen::Isometry3d::Identity()};
  bar.attached_link = "tool0";
  dut_.setObstacles({bar});
  const bool self = dut_.inSelfCollision(home());
  std::vector<std::string> touching;
  for (const auto& [a, b] : dut_.selfCollidingPairs(home(), false))
    touching.push_back(robot_.links()[static_cast<size_t>(b)].name);
  EXPECT_TRUE(self);
  bar.allowed_links = {"wrist_1_link",   "wrist_2_link",  "forearm_link",
                       "upper_arm_link", "shoulder_link", "base_link"};
  dut_.setObstacles({bar});
  EXPECT_FALSE(dut_.inSelfCollision(home()));
  dut_.clearObstacles();
  EXPECT_EQ(dut_.attachedCount(), 0);
  bar.attached_link = "no_link";
  EXPECT_THROW(dut_.setObstacles({bar}), Error);
}

TEST_F(Ur5eCollision, FoldedArmCollidesWithItself) {
  Eigen::VectorXd q = home();
  q[2] = 3.1;  // elbow folded back onto the upper arm
  EXPECT_TRUE(dut_.inSelfCollision(q));
  const auto pairs = dut_.selfCollidingPairs(q, false);
  ASSERT_FALSE(pairs.empty());
  for (const auto& [a, b] : pairs) EXPECT_FALSE(robot_.adjacent(a, b));
  EXPECT_LT(dut_.selfDistance(q, 0.1).distance_m, 0.0);
  EXPECT_GT(dut_.selfDistance(home(), 0.1).distance_m, 0.0);
}

TEST_F(Ur5eCollision, ToolJustTouchingABox) {
  KinematicsData data(robot_);
  forwardKinematics(robot_, data, home());
  const Eigen::Isometry3d tool = endEffectorPose(robot_, data);
  // The tool volume ends 0.06 m along tool z. A 0.2 m cube whose face is `gap` beyond it.
  auto place = [&](double gap) {
    Eigen::Isometry3d pose = tool;
    pose.translation() = tool * Eigen::Vector3d(0, 0, 0.06 + gap + 0.1);
    dut_.setObstacles({box("block", Eigen::Vector3d(0.2, 0.2, 0.2), pose)});
  };
  place(0.01);
  const SignedDistance d = dut_.sceneDistance(home(), 0.05);
  EXPECT_NEAR(d.distance_m, 0.01, 1e-9);
  EXPECT_EQ(robot_.links()[d.nearest.link].name, "wrist_3_link");
  EXPECT_LT((d.nearest.normal_base + tool.linear().col(2)).norm(), 1e-9);
  place(1e-5);
  EXPECT_FALSE(dut_.inCollision(home()));
  place(-1e-5);
  EXPECT_TRUE(dut_.inCollision(home()));
  EXPECT_NEAR(dut_.sceneDistance(home(), 0.05).distance_m, -1e-5, 1e-9);
}

TEST_F(Ur5eCollision, DistanceGradientMatchesFiniteDifference) {
  dut_.addObstacle(box("table", Eigen::Vector3d(1.0, 1.0, 0.05), at(-0.4, -0.3, 0.5)));
  Eigen::VectorXd q(6);
  q << 0.3, -1.2, 1.0, -1.3, -1.5, 0.2;
  const SignedDistance d = dut_.sceneDistance(q, 1.0);
  ASSERT_FALSE(d.beyond_threshold);
  const Eigen::MatrixXd jac =
      pointJacobianBase(robot_, dut_.kinematics(), d.nearest.link, d.nearest.point_on_link_base);
  const Eigen::VectorXd grad = jac.transpose() * d.nearest.normal_base;
  for (int i = 0; i < 6; ++i) {
    Eigen::VectorXd qh = q;
    qh[i] += 1e-6;
    const double fd = (dut_.sceneDistance(qh, 1.0).distance_m - d.distance_m) / 1e-6;
    EXPECT_NEAR(grad[i], fd, 1e-4) << "joint " << i;
  }
}

TEST_F(Ur5eCollision, ClonesAgreeAcrossThreads) {
  Rng rng(11);
  std::vector<Obstacle> scene;
  for (int i = 0; i < 20; ++i) {
    const double x = uniform01(rng) * 1.6 - 0.8, y = uniform01(rng) * 1.6 - 0.8,
                 z = uniform01(rng) * 1.0;
    if (std::hypot(x, y) < 0.2) continue;
    scene.push_back(box("b" + std::to_string(i), Eigen::Vector3d(0.1, 0.15, 0.2), at(x, y, z)));
  }
  dut_.setObstacles(scene);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 400; ++i) qs.push_back(robot_.randomConfiguration(rng));
  std::vector<char> serial;
  std::vector<double> serial_d;
  for (const auto& q : qs) {
    serial.push_back(dut_.inCollision(q));
    serial_d.push_back(dut_.sceneDistance(q, 0.05).distance_m);
  }
  int colliding = 0;
  for (char c : serial) colliding += c;
  EXPECT_GT(colliding, 20);
  EXPECT_LT(colliding, 380);
  std::vector<std::vector<char>> results(2);
  std::vector<std::vector<double>> distances(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t, world = dut_.clone()] {
      for (const auto& q : qs) {
        results[t].push_back(world->inCollision(q));
        distances[t].push_back(world->sceneDistance(q, 0.05).distance_m);
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(results[0], serial);
  EXPECT_EQ(results[1], serial);
  EXPECT_EQ(distances[0], serial_d);
  EXPECT_EQ(distances[1], serial_d);
}

}  // namespace
}  // namespace fmp
