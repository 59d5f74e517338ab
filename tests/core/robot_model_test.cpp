// URDF loading: the UR5e, trees, meshes through package:// and relative URIs, and bad input.
#include "fmp/core/robot_model.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fmp/core/error.h"
#include "fmp/core/mesh_io.h"
#include "test_paths.h"

namespace fmp {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(RobotModel, LoadsUr5e) {
  const RobotModel dut = RobotModel::fromUrdfFile(test::ur5eUrdf());
  EXPECT_EQ(dut.name(), "ur5e");
  ASSERT_EQ(dut.dof(), 6);
  EXPECT_EQ(dut.chainJointNames(),
            (std::vector<std::string>{"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                      "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"}));
  EXPECT_EQ(dut.links()[dut.tipLink()].name, "tool0");
  EXPECT_EQ(dut.links()[dut.baseLink()].name, "base_link");
  for (int i = 0; i < 6; ++i) {
    const double limit = i == 2 ? M_PI : 2 * M_PI;
    EXPECT_NEAR(dut.upperLimits()[i], limit, 1e-12) << i;
    EXPECT_NEAR(dut.lowerLimits()[i], -limit, 1e-12) << i;
  }
  // Fixed joints fold flange and tool0 into wrist_3_link's body.
  EXPECT_EQ(dut.links()[dut.linkIndex("tool0")].body, dut.linkIndex("wrist_3_link"));
  EXPECT_EQ(dut.bodies().size(), 7u);
  EXPECT_FALSE(dut.links()[dut.linkIndex("tool0")].collision.empty());  // the tool volume
  EXPECT_TRUE(dut.adjacent(dut.linkIndex("base_link"), dut.linkIndex("shoulder_link")));
  EXPECT_FALSE(dut.adjacent(dut.linkIndex("base_link"), dut.linkIndex("upper_arm_link")));
}

TEST(RobotModel, TreeChainHeldJointsAndDefaults) {
  RobotLoadOptions options;
  options.tip_link = "tcp";
  const RobotModel dut =
      RobotModel::fromUrdfFile(test::robotFixture("arm_with_gripper.urdf"), options);
  EXPECT_EQ(dut.chainJointNames(), (std::vector<std::string>{"rail", "j1", "j2"}));
  const Joint& right = dut.joints()[dut.jointIndex("finger_right_joint")];
  EXPECT_EQ(right.mimic_of, dut.jointIndex("finger_left_joint"));
  EXPECT_EQ(right.chain_index, -1);
  // All links still collide: every link with geometry is part of some body.
  int with_geometry = 0;
  for (const Link& l : dut.links()) with_geometry += !l.collision.empty();
  EXPECT_EQ(with_geometry, 8);
  // ft_sensor and palm are fixed to link2.
  EXPECT_EQ(dut.links()[dut.linkIndex("palm")].body, dut.linkIndex("link2"));
}

TEST(RobotModel, UnknownBaseOrTipLinkIsNamed) {
  RobotLoadOptions options;
  options.tip_link = "gripper_tip";
  const std::string msg = errorOf([&] { RobotModel::fromUrdfFile(test::ur5eUrdf(), options); });
  EXPECT_NE(msg.find("ur5e.urdf"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tip link 'gripper_tip'"), std::string::npos) << msg;
  options.tip_link = "";
  options.base_link = "nowhere";
  EXPECT_NE(errorOf([&] {
              RobotModel::fromUrdfFile(test::ur5eUrdf(), options);
            }).find("base link 'nowhere'"),
            std::string::npos);
  options.base_link = "tool0";
  options.tip_link = "base_link";
  EXPECT_NE(errorOf([&] {
              RobotModel::fromUrdfFile(test::ur5eUrdf(), options);
            }).find("is not below base link"),
            std::string::npos);
}

TEST(RobotModel, HeldJointErrors) {
  RobotLoadOptions options;
  options.tip_link = "tcp";
  options.held_joint_values["j1"] = 0.0;
  EXPECT_NE(errorOf([&] {
              RobotModel::fromUrdfFile(test::robotFixture("arm_with_gripper.urdf"), options);
            }).find("joint 'j1' is in the planning chain"),
            std::string::npos);
  options.held_joint_values = {{"finger_left_joint", 0.5}};
  EXPECT_NE(errorOf([&] {
              RobotModel::fromUrdfFile(test::robotFixture("arm_with_gripper.urdf"), options);
            }).find("outside its limits"),
            std::string::npos);
}

TEST(RobotModel, ClosedLoopIsRejectedWithTheJoints) {
  const std::string msg =
      errorOf([] { RobotModel::fromUrdfFile(test::robotFixture("closed_loop.urdf")); });
  EXPECT_NE(msg.find("closed_loop.urdf"), std::string::npos) << msg;
  EXPECT_NE(msg.find("closed loop: link 'd' is the child of joints 'bd' and 'cd'"),
            std::string::npos)
      << msg;
}

TEST(RobotModel, MalformedXmlGivesTheLine) {
  const std::string msg =
      errorOf([] { RobotModel::fromUrdfFile(test::robotFixture("malformed.urdf")); });
  EXPECT_NE(msg.find("malformed.urdf:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("malformed XML"), std::string::npos) << msg;
}

TEST(RobotModelTest, APercentSignInAValueIsRefusedBeforeUrdfdomFormatsIt) {
  // urdfdom prints a value it cannot parse with the value as the printf format: "%n" wrote
  // through a null pointer (found by fuzz/urdf_fuzz).
  const std::string xml =
      "<robot name=\"r\"><link name=\"a\"><collision><geometry><box size=\"0.4 0.par%n4 "
      "0.1\"/></geometry>"
      "</collision></link></robot>";
  const std::string msg = errorOf([&] { RobotModel::fromUrdfString(xml, "pct.urdf", "."); });
  EXPECT_NE(
      msg.find("pct.urdf:1: <box size=\"0.4 0.par%n4 0.1\">: '%' in a URDF value is not supported"),
      std::string::npos)
      << msg;
}

TEST(RobotModelTest, AMeshNameTheOsRefusesIsNotFoundNotAFilesystemError) {
  // std::filesystem threw filesystem_error ("File name too long") out of the loader (found by
  // fuzz/urdf_fuzz); it is an fmp::Error naming the mesh.
  const std::string name(5000, 'm');
  const std::string xml =
      "<robot name=\"r\"><link name=\"a\"><collision><geometry><mesh filename=\"" + name +
      ".stl\"/></geometry></collision></link></robot>";
  const std::string msg = errorOf([&] { RobotModel::fromUrdfString(xml, "long.urdf", "."); });
  EXPECT_NE(msg.find("mesh '" + name + ".stl' not found"), std::string::npos) << msg.substr(0, 200);
}

TEST(RobotModel, FloatingJointIsRejected) {
  const std::string msg =
      errorOf([] { RobotModel::fromUrdfFile(test::robotFixture("floating.urdf")); });
  EXPECT_NE(msg.find("joint 'free_flyer': type 'floating' is not supported"), std::string::npos)
      << msg;
}

TEST(RobotModel, MissingMeshNamesLinkAndUri) {
  const std::string msg =
      errorOf([] { RobotModel::fromUrdfFile(test::robotFixture("missing_mesh.urdf")); });
  EXPECT_NE(msg.find("link 'shell'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("package://ghost_description/meshes/shell.stl"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
}

TEST(RobotModel, MissingFileAndNotUrdf) {
  EXPECT_NE(errorOf([] {
              RobotModel::fromUrdfFile("/nonexistent/robot.urdf");
            }).find("/nonexistent/robot.urdf: URDF file not found"),
            std::string::npos);
  const std::string msg = errorOf([] {
    RobotModel::fromUrdfString(
        "<robot name='x'><joint name='j' type='fixed'><parent link='a'/><child "
        "link='b'/></joint></robot>",
        "inline.urdf", ".");
  });
  EXPECT_NE(msg.find("inline.urdf: not a valid URDF"), std::string::npos) << msg;
}

TEST(RobotModel, ConfigurationChecks) {
  const RobotModel dut = RobotModel::fromUrdfFile(test::ur5eUrdf());
  EXPECT_NO_THROW(dut.checkConfiguration(Eigen::VectorXd::Zero(6)));
  const std::string msg =
      errorOf([&] { dut.checkConfiguration(Eigen::VectorXd::Constant(6, 7.0)); });
  EXPECT_NE(msg.find("joint 'shoulder_pan_joint' (q[0]) = 7 is outside its limits"),
            std::string::npos)
      << msg;
}

/// A cube mesh of edge `edge`, centred on the origin.
TriangleMesh cube(double edge) {
  TriangleMesh m;
  const double h = edge / 2;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

TEST(RobotModel, MeshesInEveryFormatThroughPackageAndRelativeUris) {
  test::ScratchDir dir;
  const auto pkg = dir.path() / "share" / "cube_description";
  std::filesystem::create_directories(pkg / "meshes");
  std::filesystem::create_directories(dir.path() / "urdf" / "local");
  const TriangleMesh mesh = cube(0.2);
  saveMesh(mesh, (pkg / "meshes" / "cube.stl").string(), "stlb");
  saveMesh(mesh, (pkg / "meshes" / "cube.obj").string(), "obj");
  saveMesh(mesh, (pkg / "meshes" / "cube.dae").string(), "collada");
  saveMesh(mesh, (dir.path() / "urdf" / "local" / "cube.gltf").string(), "gltf2");
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="cubes">
  <link name="base"/>
  <link name="l_stl"><collision><geometry><mesh filename="package://cube_description/meshes/cube.stl"/></geometry></collision></link>
  <link name="l_obj"><collision><geometry><mesh filename="package://cube_description/meshes/cube.obj" scale="2 2 2"/></geometry></collision></link>
  <link name="l_dae"><collision><geometry><mesh filename="package://cube_description/meshes/cube.dae"/></geometry></collision></link>
  <link name="l_gltf"><collision><geometry><mesh filename="local/cube.gltf"/></geometry></collision></link>
  <joint name="a" type="continuous"><parent link="base"/><child link="l_stl"/></joint>
  <joint name="b" type="continuous"><parent link="l_stl"/><child link="l_obj"/></joint>
  <joint name="c" type="continuous"><parent link="l_obj"/><child link="l_dae"/></joint>
  <joint name="d" type="continuous"><parent link="l_dae"/><child link="l_gltf"/></joint>
</robot>
)";
  const std::string path = (dir.path() / "urdf" / "cubes.urdf").string();
  std::ofstream(path) << urdf;
  RobotLoadOptions options;
  options.package_paths = {(dir.path() / "share").string()};
  const RobotModel dut = RobotModel::fromUrdfFile(path, options);
  const std::map<std::string, double> expected_half = {
      {"l_stl", 0.1}, {"l_obj", 0.2}, {"l_dae", 0.1}, {"l_gltf", 0.1}};
  for (const auto& [name, half] : expected_half) {
    const Link& link = dut.links()[dut.linkIndex(name)];
    ASSERT_EQ(link.collision.size(), 1u) << name;
    const Mesh& m = std::get<Mesh>(link.collision[0].shape);
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e9), lo = Eigen::Vector3d::Constant(1e9);
    for (const Eigen::Vector3d& v : m.mesh->vertices) {
      hi = hi.cwiseMax(v);
      lo = lo.cwiseMin(v);
    }
    EXPECT_NEAR(hi.x(), half, 1e-6) << name;
    EXPECT_NEAR(lo.z(), -half, 1e-6) << name;
    EXPECT_EQ(m.mesh->faces.size(), 12u) << name;
  }
  // Without the package path the package:// URI cannot be resolved, and the message says where it
  // looked.
  const std::string msg = errorOf([&] { RobotModel::fromUrdfFile(path); });
  EXPECT_NE(msg.find("link 'l_stl'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("searched"), std::string::npos) << msg;
}

TEST(MeshIo, AreaVolumeAndErrors) {
  const TriangleMesh m = cube(2.0);
  EXPECT_NEAR(surfaceArea(m), 24.0, 1e-12);
  EXPECT_NEAR(enclosedVolume(m), 8.0, 1e-12);
  EXPECT_NE(errorOf([] {
              loadMesh("/nonexistent/mesh.stl");
            }).find("/nonexistent/mesh.stl: mesh file not found"),
            std::string::npos);
  test::ScratchDir dir;
  const std::string junk = (dir.path() / "junk.stl").string();
  std::ofstream(junk) << "this is not a mesh";
  EXPECT_NE(errorOf([&] { loadMesh(junk); }).find(junk), std::string::npos);
}

TEST(RobotConfig, SaveAndReloadDisabledPairs) {
  test::ScratchDir dir;
  RobotModel dut = RobotModel::fromUrdfFile(test::ur5eUrdf());
  dut.setDisabledPairs({{"base_link", "wrist_3_link", "never"}});
  const std::string config = (dir.path() / "ur5e.fmp.json").string();
  dut.saveConfig(config);
  RobotLoadOptions options;
  options.config_path = config;
  const RobotModel again = RobotModel::fromUrdfFile(test::ur5eUrdf(), options);
  EXPECT_TRUE(
      again.collisionDisabled(again.linkIndex("base_link"), again.linkIndex("wrist_3_link")));
  EXPECT_FALSE(
      again.collisionDisabled(again.linkIndex("base_link"), again.linkIndex("wrist_2_link")));
  std::ofstream(config) << R"({"disabled_collision_pairs": [{"a": "base_link", "b": "gripper"}]})";
  const std::string msg = errorOf([&] { RobotModel::fromUrdfFile(test::ur5eUrdf(), options); });
  EXPECT_NE(msg.find("/disabled_collision_pairs/0/b: unknown link 'gripper'"), std::string::npos)
      << msg;
}

}  // namespace
}  // namespace fmp
