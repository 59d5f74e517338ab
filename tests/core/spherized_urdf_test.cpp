// Sphere models read from spherized URDFs, and the on-disk cache of fitted sphere models.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/fixtures.h"
#include "fmp/core/cache.h"
#include "fmp/core/robot_model.h"
#include "fmp/core/sphere_model.h"

namespace fmp {
namespace {

using test::errorMessage;
using test::hasSubstr;
using test::TempDir;

/// A two-joint arm: base, upper (revolute about z), a fixed "flange" 0.3 m up the upper link,
/// fore (revolute about y at the flange); cylinders on upper and fore.
constexpr const char* kArm = R"(<robot name="arm">
  <link name="base"/>
  <link name="upper"><collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision></link>
  <link name="flange"/>
  <link name="fore"><collision><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.05 0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="mount" type="fixed"><parent link="upper"/><child link="flange"/><origin xyz="0 0 0.3"/></joint>
  <joint name="j2" type="revolute"><parent link="flange"/><child link="fore"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>)";

RobotModel arm(const TempDir& dir) {
  std::ofstream(dir.file("arm.urdf")) << kArm;
  return RobotModel::fromUrdfFile(dir.file("arm.urdf"));
}

TEST(SpherizedUrdf, ReadsCountsRadiiAndMovesSpheresOntoTheirBodies) {
  TempDir dir;
  const RobotModel robot = arm(dir);
  // Written as VAMP's *_spherized.urdf files are: one <collision> per sphere, joints kept.
  std::ofstream(dir.file("arm_spherized.urdf")) << R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper">
    <collision><origin rpy="0 0 0" xyz="0 0 0.05"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin rpy="0 0 0" xyz="0 0 0.15"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin rpy="0 0 0" xyz="0 0 0.25"/><geometry><sphere radius="0.045"/></geometry></collision>
    <visual><geometry><cylinder radius="0.04" length="0.3"/></geometry></visual>
  </link>
  <link name="flange">
    <collision><origin xyz="0.01 0.02 0.03"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0.05 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><geometry><box size="0.2 0.05 0.05"/></geometry></collision>
    <collision><origin xyz="0.15 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
)";
  const SpherizedUrdf read = readSpherizedUrdf(robot, dir.file("arm_spherized.urdf"));
  ASSERT_EQ(read.spheres.size(), 6u);
  EXPECT_EQ(read.links, 3);
  EXPECT_EQ(read.ignored_shapes, 1);  // the box
  EXPECT_EQ(read.hash.rfind("fnv1a64:", 0), 0u);
  const int upper = robot.findLink("upper"), fore = robot.findLink("fore");
  // Bodies in model order: upper's three, the flange's (folded into upper), then fore's two.
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(read.spheres[k].body, upper);
  EXPECT_DOUBLE_EQ(read.spheres[1].radius_m, 0.045);
  EXPECT_TRUE(read.spheres[1].center_body.isApprox(Eigen::Vector3d(0, 0, 0.15)));
  // The flange sphere: 0.3 m up the upper body plus its own offset.
  EXPECT_TRUE(read.spheres[3].center_body.isApprox(Eigen::Vector3d(0.01, 0.02, 0.33), 1e-12));
  EXPECT_DOUBLE_EQ(read.spheres[3].radius_m, 0.02);
  EXPECT_EQ(read.spheres[4].body, fore);
  EXPECT_TRUE(read.spheres[5].center_body.isApprox(Eigen::Vector3d(0.15, 0, 0)));
  // Its cover of the fore box leaves the box's far corners out: measured, not assumed.
  const std::vector<BodySphereFit> fit = measureSphereFit(robot, read.spheres);
  ASSERT_EQ(fit.size(), 2u);
  EXPECT_GT(fit[1].covering_error_m, 0.0);
}

TEST(SpherizedUrdf, ASphereOnAnUnknownLinkOrABadRadiusIsRefusedNamingFileLineLinkAndValue) {
  TempDir dir;
  const RobotModel robot = arm(dir);
  std::ofstream(dir.file("other.urdf")) << R"(<robot name="other">
  <link name="upper"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="wrist_3_link">
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
</robot>)";
  EXPECT_EQ(errorMessage([&] { readSpherizedUrdf(robot, dir.file("other.urdf")); }),
            dir.file("other.urdf") +
                ":4: link 'wrist_3_link': robot 'arm' has no such link (a sphere model for "
                "another robot?)");
  std::ofstream(dir.file("bad.urdf")) << R"(<robot name="arm">
  <link name="upper"><collision><geometry><sphere radius="-0.05"/></geometry></collision></link>
</robot>)";
  EXPECT_EQ(errorMessage([&] { readSpherizedUrdf(robot, dir.file("bad.urdf")); }),
            dir.file("bad.urdf") +
                ":2: link 'upper': <sphere radius>: expected a positive number, got '-0.05'");
  std::ofstream(dir.file("none.urdf")) << "<robot name=\"arm\"><link name=\"upper\"/></robot>";
  EXPECT_TRUE(hasSubstr(errorMessage([&] { readSpherizedUrdf(robot, dir.file("none.urdf")); }),
                        "not a spherized URDF"));
}

TEST(SphereModelCache, AFitIsComputedOnceThenReadBackBitForBit) {
  TempDir dir;
  const RobotModel robot = arm(dir);
  ASSERT_TRUE(robot.collisionSpheres().empty());
  ::setenv("FMP_CACHE_DIR", dir.file("cache").c_str(), 1);
  const std::vector<CollisionSphere> fitted = fitSphereModel(robot).spheres;
  const std::vector<CollisionSphere> first = robotSpheres(robot);
  int files = 0;
  std::filesystem::path cached;
  for (const auto& e : std::filesystem::directory_iterator(cacheFolder("spheres"))) {
    ++files;
    cached = e.path();
  }
  ASSERT_EQ(files, 1);
  const std::vector<CollisionSphere> second = robotSpheres(robot);
  ASSERT_EQ(first.size(), fitted.size());
  ASSERT_EQ(second.size(), fitted.size());
  for (size_t k = 0; k < fitted.size(); ++k) {
    EXPECT_EQ(first[k].body, fitted[k].body);
    EXPECT_EQ(second[k].center_body, fitted[k].center_body);
    EXPECT_EQ(second[k].radius_m, fitted[k].radius_m);
  }
  // The second call read the file: a changed radius there comes back.
  std::string text = readCacheFile(cached);
  const std::string radius = nlohmann::json(fitted[0].radius_m).dump();
  ASSERT_NE(text.find(radius), std::string::npos);
  text.replace(text.find(radius), radius.size(), "0.5");
  ASSERT_TRUE(writeCacheFile(cached, text));
  EXPECT_EQ(robotSpheres(robot)[0].radius_m, 0.5);
  ::unsetenv("FMP_CACHE_DIR");
}

}  // namespace
}  // namespace fmp
