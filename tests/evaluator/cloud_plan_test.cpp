// Point clouds from .npy/.ply files, the robot self-filter, voxel obstacles and planOnCloud.
#include "fmp/evaluator/cloud_plan.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/sphere_model.h"
#include "fmp/core/tessellate.h"
#include "fmp/policy/policy.h"

namespace fmp::evaluator {
namespace {

using test::q6;
using test::ur5e;

std::string errorOf(const std::function<void()>& f) { return fmp::test::errorMessage(f); }

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

/// A numpy 1.0 file: header padded so the data starts at a multiple of 64, as numpy writes it.
std::string npy(const std::string& descr, const std::string& shape, const std::string& data,
                const std::string& fortran = "False") {
  std::string header =
      "{'descr': '" + descr + "', 'fortran_order': " + fortran + ", 'shape': " + shape + ", }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  return out + header + data;
}

template <class T>
std::string raw(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  std::memcpy(out.data(), values.data(), out.size());
  return out;
}

TEST(ReadPointCloud, NpyFloat32AndFloat64) {
  test::TempDir dir;
  writeBytes(dir.file("a.npy"), npy("<f4", "(2, 3)", raw<float>({1, 2, 3, 4, 5, 6})));
  writeBytes(dir.file("b.npy"), npy("<f8", "(2, 3)", raw<double>({0.5, -1, 2, 3, 4, 1e-3})));
  const auto a = readPointCloud(dir.file("a.npy"));
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[1], Eigen::Vector3f(4, 5, 6));
  const auto b = readPointCloud(dir.file("b.npy"));
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0], Eigen::Vector3f(0.5f, -1, 2));
  EXPECT_FLOAT_EQ(b[1].z(), 1e-3f);

  // Format 2.0: a 4-byte header length.
  std::string v1 = npy("<f4", "(1, 3)", raw<float>({7, 8, 9}));
  const uint32_t header_len = static_cast<unsigned char>(v1[8]);
  std::string v2 = "\x93NUMPY";
  v2 += '\x02';
  v2 += '\x00';
  v2 += raw<uint32_t>({header_len});
  v2 += v1.substr(10);
  writeBytes(dir.file("c.npy"), v2);
  const auto c = readPointCloud(dir.file("c.npy"));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], Eigen::Vector3f(7, 8, 9));
}

TEST(ReadPointCloud, NpyRejectsWrongShapeDtypeOrderAndTruncation) {
  test::TempDir dir;
  writeBytes(dir.file("shape.npy"), npy("<f4", "(3, 2)", raw<float>({1, 2, 3, 4, 5, 6})));
  EXPECT_EQ(errorOf([&] { readPointCloud(dir.file("shape.npy")); }),
            dir.file("shape.npy") + ": shape (3, 2), expected (P, 3)");
  writeBytes(dir.file("dtype.npy"), npy("<i4", "(1, 3)", raw<int32_t>({1, 2, 3})));
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { readPointCloud(dir.file("dtype.npy")); }),
                                   "dtype '<i4', expected float32 or float64"));
  writeBytes(dir.file("f.npy"), npy("<f4", "(1, 3)", raw<float>({1, 2, 3}), "True"));
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { readPointCloud(dir.file("f.npy")); }),
                                   "fortran_order is True"));
  writeBytes(dir.file("short.npy"), npy("<f4", "(2, 3)", raw<float>({1, 2, 3})));
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { readPointCloud(dir.file("short.npy")); }),
                                   "short.npy: truncated: shape (2, 3) needs 24 bytes"));
  writeBytes(dir.file("big.npy"), npy("<f4", "(10000001, 3)", ""));
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { readPointCloud(dir.file("big.npy")); }),
                                   "big.npy: 10000001 points, more than the cap of 10000000"));
  writeBytes(dir.file("x.txt"), "1 2 3\n");
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { readPointCloud(dir.file("x.txt")); }),
                                   "unknown point cloud format '.txt'"));
}

TEST(ReadPointCloud, PlyAsciiWithExtraPropertyAndElement) {
  test::TempDir dir;
  writeBytes(dir.file("a.ply"),
             "ply\nformat ascii 1.0\ncomment from a test\nelement camera 1\nproperty float fx\n"
             "element vertex 2\nproperty float x\nproperty uchar red\nproperty float y\n"
             "property list uchar int tags\nproperty double z\nelement face 1\n"
             "property list uchar int vertex_indices\nend_header\n"
             "500\n0.1 255 0.2 2 7 8 0.3\n-1 0 -2 0 -3\n3 0 1 1\n");
  const auto points = readPointCloud(dir.file("a.ply"));
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0], Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(points[1], Eigen::Vector3f(-1, -2, -3));
}

TEST(ReadPointCloud, PlyBinaryLittleEndianWithExtraProperty) {
  test::TempDir dir;
  std::string body;
  for (int i = 0; i < 3; ++i) {
    const float x = static_cast<float>(i), y = 2.0f * static_cast<float>(i);
    const double z = -0.5 * i;
    const unsigned char alpha = 200;
    const int16_t label = -7;
    body += raw<float>({x});
    body += std::string(1, static_cast<char>(alpha));
    body += raw<float>({y});
    body += raw<double>({z});
    body += raw<int16_t>({label});
  }
  writeBytes(dir.file("b.ply"),
             "ply\r\nformat binary_little_endian 1.0\r\nelement vertex 3\r\nproperty float x\r\n"
             "property uchar alpha\r\nproperty float y\r\nproperty double z\r\n"
             "property short label\r\nend_header\r\n" +
                 body);
  const auto points = readPointCloud(dir.file("b.ply"));
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[2], Eigen::Vector3f(2, 4, -1));

  writeBytes(dir.file("short.ply"),
             "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
             "property uchar alpha\nproperty float y\nproperty double z\nproperty short label\n"
             "end_header\n" +
                 body.substr(0, body.size() - 3));
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { readPointCloud(dir.file("short.ply")); }),
                                   "short.ply: truncated binary body in element vertex 2"));
}

TEST(ReadPointCloud, PlyErrorsNameTheLineOrField) {
  test::TempDir dir;
  writeBytes(dir.file("be.ply"), "ply\nformat binary_big_endian 1.0\nend_header\n");
  EXPECT_EQ(errorOf([&] { readPointCloud(dir.file("be.ply")); }),
            dir.file("be.ply") +
                ":2: format 'binary_big_endian', expected ascii or binary_little_endian");
  writeBytes(dir.file("int.ply"),
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n");
  EXPECT_EQ(errorOf([&] { readPointCloud(dir.file("int.ply")); }),
            dir.file("int.ply") +
                ": element vertex: property x must be float or double, not an integer or a list");
  writeBytes(dir.file("bad.ply"),
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n4 five 6\n");
  EXPECT_EQ(errorOf([&] { readPointCloud(dir.file("bad.ply")); }),
            dir.file("bad.ply") + ":9: vertex 1, property y: expected a number");
}

/// Points on the robot's own collision surfaces at `q` (sampled from its link geometry, not
/// from the sphere model), in the base frame.
std::vector<Eigen::Vector3f> robotSurfacePoints(const RobotModel& robot, const Eigen::VectorXd& q) {
  KinematicsData kin(robot);
  forwardKinematics(robot, kin, q);
  std::vector<Eigen::Vector3f> points;
  for (int body : robot.bodies()) {
    const std::vector<Eigen::Vector3d> on_body = sampleBodySurface(robot, body, 400, 11);
    for (const Eigen::Vector3d& p : on_body)
      points.push_back((kin.base_T_link[static_cast<size_t>(body)] * p).cast<float>());
  }
  return points;
}

/// Least distance (m) from `p` to the surface of any of the robot's spheres at `q`.
double sphereClearance(const RobotModel& robot, const Eigen::VectorXd& q,
                       const Eigen::Vector3d& p) {
  KinematicsData kin(robot);
  forwardKinematics(robot, kin, q);
  double least = 1e9;
  for (const CollisionSphere& s : robotSpheres(robot)) {
    const Eigen::Vector3d c = kin.base_T_link[static_cast<size_t>(s.body)] * s.center_body;
    least = std::min(least, (p - c).norm() - s.radius_m);
  }
  return least;
}

TEST(RemoveRobotPoints, RemovesTheRobotAndKeepsABoxBesideIt) {
  const RobotModel& robot = ur5e();
  const Eigen::VectorXd q = q6(0.3, -1.2, 1.4, -1.8, -1.57, 0.2);
  const std::vector<Eigen::Vector3f> on_robot = robotSurfacePoints(robot, q);
  ASSERT_GT(on_robot.size(), 1000u);

  Eigen::Isometry3d box_pose = Eigen::Isometry3d::Identity();
  box_pose.translation() = Eigen::Vector3d(0.0, 0.7, 0.15);
  const TriangleMesh box = tessellate(Box{Eigen::Vector3d(0.2, 0.2, 0.3)});
  std::vector<Eigen::Vector3f> beside;
  for (const Eigen::Vector3d& p : sampleTriangles(box, 2000, 5)) {
    const Eigen::Vector3d p_base = box_pose * p;
    ASSERT_GE(sphereClearance(robot, q, p_base), 0.3) << "the box must stand clear of the robot";
    beside.push_back(p_base.cast<float>());
  }

  std::vector<Eigen::Vector3f> cloud = on_robot;
  cloud.insert(cloud.end(), beside.begin(), beside.end());
  cloud.push_back(Eigen::Vector3f(NAN, 0, 0));
  const SelfFilterResult dut = removeRobotPoints(robot, q, cloud);
  EXPECT_EQ(dut.points_in, static_cast<int64_t>(cloud.size()));
  EXPECT_EQ(dut.points_removed, static_cast<int64_t>(on_robot.size()));
  EXPECT_EQ(dut.points_invalid, 1);
  ASSERT_EQ(dut.kept.size(), beside.size());
  for (size_t i = 0; i < beside.size(); ++i) EXPECT_EQ(dut.kept[i], beside[i]);

  // At another configuration the robot is elsewhere: most of those points stay.
  const SelfFilterResult moved =
      removeRobotPoints(robot, q6(2.5, -1.2, 1.4, -1.8, -1.57, 0.2), on_robot, 0.0);
  EXPECT_GT(moved.kept.size(), on_robot.size() / 4);
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { removeRobotPoints(robot, q, cloud, -0.01); }),
                                   "self-filter margin: expected a finite value >= 0 m"));
}

TEST(CloudObstacles, MergesRunsAlongXAndCoversEveryPoint) {
  const std::vector<Eigen::Vector3f> points = {{0.01f, 0.01f, 0.01f},   {0.03f, 0.01f, 0.01f},
                                               {0.05f, 0.015f, 0.019f}, {0.09f, 0.01f, 0.01f},
                                               {0.01f, 0.03f, 0.01f},   {0.011f, 0.012f, 0.013f}};
  const CloudObstacles dut = cloudObstacles(points, 0.02);
  EXPECT_EQ(dut.voxels, 5);
  ASSERT_EQ(dut.boxes.size(), 3u);  // x cells 0-2 in one run, x cell 4 alone, y cell 1 alone
  const Box& run = std::get<Box>(dut.boxes[0].shape);
  EXPECT_NEAR(run.size_m.x(), 0.06, 1e-12);
  EXPECT_NEAR(dut.boxes[0].base_T_shape.translation().x(), 0.03, 1e-12);
  for (const Eigen::Vector3f& p : points) {
    bool inside = false;
    for (const Obstacle& o : dut.boxes) {
      const Eigen::Vector3d local = o.base_T_shape.inverse() * p.cast<double>();
      inside |=
          (local.cwiseAbs().array() <= std::get<Box>(o.shape).size_m.array() / 2 + 1e-9).all();
    }
    EXPECT_TRUE(inside) << p.transpose();
  }
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { cloudObstacles(points, 0.0); }),
                                   "voxel: expected a finite edge > 0 m"));
  std::vector<Eigen::Vector3f> scattered;
  for (int i = 0; i <= kMaxCloudObstacles; ++i)
    scattered.emplace_back(static_cast<float>(i % 200) * 0.1f, static_cast<float>(i / 200) * 0.1f,
                           0.0f);
  EXPECT_TRUE(fmp::test::hasSubstr(errorOf([&] { cloudObstacles(scattered, 0.02); }),
                                   "more than the cap of 20000 obstacles"));
}

TEST(PlanOnCloud, ShippedModelPlansFromStartToGoal) {
  const RobotModel& robot = ur5e();
  const auto policy =
      policy::FlowPolicy::load(std::string(FMP_SOURCE_DIR) + "/models/ur5e-fmp.pt", robot);
  // A table top far below and beside the arm, plus the robot's own points at the start.
  const Eigen::VectorXd start = test::start(), goal = test::goal();
  std::vector<Eigen::Vector3f> cloud = robotSurfacePoints(robot, start);
  const int64_t robot_points = static_cast<int64_t>(cloud.size());
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j)
      cloud.emplace_back(0.305f + 0.01f * static_cast<float>(i),
                         -0.195f + 0.01f * static_cast<float>(j), -0.3f);
  }
  CloudPlanSettings settings;
  settings.sample.candidates = 16;
  const CloudPlanResult dut = planOnCloud(*policy, robot, cloud, start, goal, settings);
  EXPECT_EQ(dut.points_in, static_cast<int64_t>(cloud.size()));
  EXPECT_EQ(dut.points_removed, robot_points);
  EXPECT_EQ(dut.points_kept, 1600);
  EXPECT_EQ(dut.obstacles, 20);  // 20 rows of 20 voxels along y, each row one run along x
  EXPECT_EQ(dut.candidates, 16);
  ASSERT_FALSE(dut.path.empty());
  EXPECT_LE((dut.path.front() - start).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_DOUBLE_EQ(dut.step_rad, policy->maxStepRad());
  if (dut.satisfied) {
    EXPECT_TRUE(dut.goal_completion == "joined" || dut.goal_completion == "at_goal")
        << dut.goal_completion;
    EXPECT_LE((dut.path.back() - goal).cwiseAbs().maxCoeff(), 1e-9);
  }
  double largest = 0.0;
  for (size_t i = 1; i < dut.path.size(); ++i)
    largest = std::max(largest, (dut.path[i] - dut.path[i - 1]).cwiseAbs().maxCoeff());
  EXPECT_LE(largest, dut.step_rad + 1e-9);
  EXPECT_GT(dut.times.total_s, 0.0);

  const Eigen::VectorXd five = Eigen::VectorXd::Zero(5);
  EXPECT_EQ(errorOf([&] { planOnCloud(*policy, robot, cloud, five, goal, settings); }),
            "start: 5 joint values, expected 6 (the joints of " + robot.name() + ")");
}

}  // namespace
}  // namespace fmp::evaluator
