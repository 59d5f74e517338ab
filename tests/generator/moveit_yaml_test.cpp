// Tests of reading MoveIt PlanningScene YAML as MoveIt, its YAML tools and robowflex
// (MotionBenchMaker) write it: both ACM row forms, key order and flow style, fixed frames,
// planes, meshes by resource path and the one warning line that names ignored fields.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/log.h"
#include "fmp/db/database.h"
#include "fmp/generator/scene_io.h"
#include "fmp/generator/scene_store.h"

namespace fmp::generator {
namespace {

namespace fs = std::filesystem;
using fmp::test::errorMessage;
using fmp::test::hasSubstr;
using fmp::test::TempDir;

const std::string kData = std::string(FMP_TEST_DATA_DIR) + "/moveit/";

Eigen::Matrix3d rotZ(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

void expectPose(const Eigen::Isometry3d& actual, const Eigen::Vector3d& t, const Eigen::Matrix3d& r,
                const std::string& what) {
  EXPECT_LT((actual.translation() - t).norm(), 1e-9)
      << what << " translation " << actual.translation().transpose();
  EXPECT_LT((actual.linear() - r).norm(), 1e-9) << what << " rotation\n" << actual.linear();
}

/// Everything of an obstacle an import keeps, as text, to compare two reads exactly.
std::string describe(const Obstacle& o) {
  std::ostringstream s;
  s.precision(17);
  s << o.name << " " << shapeKind(o.shape) << " |";
  if (const auto* b = std::get_if<Box>(&o.shape)) s << b->size_m.transpose();
  if (const auto* c = std::get_if<Cylinder>(&o.shape)) s << c->radius_m << " " << c->length_m;
  if (const auto* p = std::get_if<Sphere>(&o.shape)) s << p->radius_m;
  if (const auto* m = std::get_if<Mesh>(&o.shape)) {
    for (const Eigen::Vector3d& v : m->mesh->vertices) s << " " << v.transpose();
  }
  s << "| " << o.base_T_shape.matrix().reshaped().transpose() << " | held by '" << o.attached_link
    << "' | allowed:";
  for (const std::string& link : o.allowed_links) s << " " << link;
  return s.str();
}

std::vector<std::string> describe(const std::vector<Obstacle>& obstacles) {
  std::vector<std::string> out;
  for (const Obstacle& o : obstacles) out.push_back(describe(o));
  return out;
}

/// What spdlog's default logger prints while `body` runs.
template <typename Body>
std::string logOf(Body&& body) {
  std::ostringstream text;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text);
  sink->set_pattern("%v");
  const auto logger = spdlog::default_logger();
  const spdlog::level::level_enum level = logger->level();
  logger->set_level(spdlog::level::warn);
  logger->sinks().push_back(sink);
  try {
    body();
  } catch (...) {
    logger->sinks().pop_back();
    logger->set_level(level);
    throw;
  }
  logger->sinks().pop_back();
  logger->set_level(level);
  return text.str();
}

const Obstacle& named(const ImportedScene& scene, const std::string& name) {
  const auto it = std::find_if(scene.obstacles.begin(), scene.obstacles.end(),
                               [&](const Obstacle& o) { return o.name == name; });
  if (it == scene.obstacles.end()) throw Error("no obstacle '" + name + "'");
  return *it;
}

// ------------------------------------------------------------------------------------------
// Both ACM row forms, key order, flow style

TEST(ReadMoveItSceneTest, PlainListRowsAsMotionBenchMakerWritesThemAreRead) {
  const ImportedScene dut = readMoveItScene(kData + "mbm_rows_scene.yaml", "base_link");
  EXPECT_EQ(dut.name, "mbm_fixture");
  ASSERT_EQ(dut.obstacles.size(), 3u);
  using Pair = std::pair<std::string, std::string>;
  const std::vector<Pair> expected{{"base_link", "shoulder_link"},
                                   {"base_link", "table"},
                                   {"upper_arm_link", "forearm_link"},
                                   {"wrist_3_link", "box"}};
  EXPECT_EQ(dut.allowed_pairs, expected);
  EXPECT_TRUE(dut.allowed_everywhere.empty());  // default_entry_values: [false]
  EXPECT_TRUE(dut.ignored_fields.empty());      // nothing in it fmp cannot honour
  // Quaternions and points as lists: the box turned 45 degrees about z.
  expectPose(named(dut, "box").base_T_shape, {0.5, 0.3, 0.2}, rotZ(M_PI / 4), "box");
  expectPose(named(dut, "table").base_T_shape, {0.6, 0.0, -0.05}, Eigen::Matrix3d::Identity(),
             "table");
}

TEST(ReadMoveItSceneTest, BothRowFormsAndReorderedFlowStyleGiveTheSameScene) {
  const ImportedScene rows = readMoveItScene(kData + "mbm_rows_scene.yaml", "base_link");
  for (const char* other : {"mbm_enabled_scene.yaml", "mbm_flow_scene.yaml"}) {
    const ImportedScene dut = readMoveItScene(kData + other, "base_link");
    EXPECT_EQ(describe(dut.obstacles), describe(rows.obstacles)) << other;
    EXPECT_EQ(dut.allowed_pairs, rows.allowed_pairs) << other;
    EXPECT_EQ(dut.allowed_everywhere, rows.allowed_everywhere) << other;
    EXPECT_EQ(dut.name, rows.name) << other;
    EXPECT_TRUE(dut.ignored_fields.empty()) << other;
  }
}

TEST(ImportMoveItTest, PackagePathsOfTheImportReachTheScenesMeshes) {
  TempDir dir;
  fs::create_directories(dir.path() / "pkgs" / "my_meshes" / "meshes");
  fs::copy_file(kData + "block.obj", dir.path() / "pkgs" / "my_meshes" / "meshes" / "b.obj");
  std::ofstream(dir.file("pkg.yaml"))
      << "world:\n  collision_objects:\n    - id: part\n      pose: {position: {x: 0.6, y: 0, z: "
         "0.9}}\n      meshes:\n        - resource: package://my_meshes/meshes/b.obj\n";
  db::Database db = db::Database::open(dir.file("pkg.db"));
  ImportOptions options;
  options.points = 64;
  const RobotModel& robot = fmp::test::ur5e();
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          importMoveIt(db, dir.file("pkg.yaml"), kData + "ur5e_request.yaml", robot,
                                       options);
                        }),
                        "cannot load the mesh 'package://my_meshes/meshes/b.obj'"));
  options.package_paths = {(dir.path() / "pkgs").string()};
  const Scene scene = loadScene(
      db, importMoveIt(db, dir.file("pkg.yaml"), kData + "ur5e_request.yaml", robot, options));
  ASSERT_EQ(scene.obstacles.size(), 1u);
  EXPECT_TRUE(std::holds_alternative<Mesh>(scene.obstacles[0].shape));
}

TEST(ImportMoveItTest, BothRowFormsGiveIdenticalImportedProblems) {
  TempDir dir;
  db::Database db = db::Database::open(dir.file("forms.db"));
  ImportOptions options;
  options.points = 64;
  const RobotModel& robot = fmp::test::ur5e();
  std::vector<Scene> scenes;
  for (const char* file :
       {"mbm_rows_scene.yaml", "mbm_enabled_scene.yaml", "mbm_flow_scene.yaml"}) {
    const int64_t id = importMoveIt(db, kData + file, kData + "ur5e_request.yaml", robot, options);
    scenes.push_back(loadScene(db, id));
  }
  ASSERT_EQ(scenes[0].obstacles.size(), 3u);
  // The matrix reached the obstacles: the table may touch the base, the box the last wrist.
  EXPECT_EQ(scenes[0].obstacles[0].name, "table");
  EXPECT_EQ(scenes[0].obstacles[0].allowed_links, std::vector<std::string>{"base_link"});
  EXPECT_EQ(scenes[0].obstacles[1].allowed_links, std::vector<std::string>{"wrist_3_link"});
  EXPECT_TRUE(scenes[0].obstacles[2].allowed_links.empty());
  for (size_t k = 1; k < scenes.size(); ++k) {
    EXPECT_EQ(describe(scenes[k].obstacles), describe(scenes[0].obstacles)) << k;
    EXPECT_EQ(scenes[k].metadata["request"], scenes[0].metadata["request"]) << k;
    EXPECT_EQ(scenes[k].metadata["allowed_contacts"], scenes[0].metadata["allowed_contacts"]) << k;
  }
  EXPECT_FALSE(scenes[0].metadata["source"].contains("ignored_fields"));
  for (int64_t id = 2; id <= 3; ++id) {
    EXPECT_EQ(loadProblem(db, id).start, loadProblem(db, 1).start) << id;
    EXPECT_EQ(loadProblem(db, id).goal, loadProblem(db, 1).goal) << id;
  }
}

TEST(ReadMoveItSceneTest, BlockStyleRowsAndTheirErrors) {
  TempDir dir;
  const std::string objects = R"(world:
  collision_objects:
    - id: mount
      header: {frame_id: base_link}
      primitives: [{type: box, dimensions: [0.3, 0.3, 0.02]}]
)";
  std::ofstream(dir.file("block.yaml")) << objects << R"(allowed_collision_matrix:
  entry_names:
    - base_link
    - mount
  entry_values:
    -
      - false
      - true
    -
      - true
      - false
)";
  const ImportedScene dut = readMoveItScene(dir.file("block.yaml"), "base_link");
  EXPECT_EQ(dut.allowed_pairs,
            (std::vector<std::pair<std::string, std::string>>{{"base_link", "mount"}}));

  std::ofstream(dir.file("short.yaml"))
      << objects << "allowed_collision_matrix:\n  entry_names: [base_link, mount]\n"
      << "  entry_values:\n    - [false, true]\n    - [true]\n";
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { readMoveItScene(dir.file("short.yaml"), "base_link"); }),
                "short.yaml:10: allowed_collision_matrix/entry_values/1: expected 2 values, got "
                "[true]"));
  std::ofstream(dir.file("scalar.yaml"))
      << objects << "allowed_collision_matrix:\n  entry_names: [base_link, mount]\n"
      << "  entry_values: [[false, true], yes]\n";
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { readMoveItScene(dir.file("scalar.yaml"), "base_link"); }),
                "allowed_collision_matrix/entry_values/1: expected a row of 2 booleans ([...] or "
                "{enabled: [...]}), got 'yes'"));
}

// ------------------------------------------------------------------------------------------
// Fixed frames, planes, meshes by resource, ignored fields

TEST(ReadMoveItSceneTest, FixedFrameTransformsPlaceObjectsInTheirFrames) {
  const ImportedScene dut = readMoveItScene(kData + "frames_scene.yaml", "base_link");
  // world -> table_frame (0.6, 0, 0), 90 deg about z -> shelf_frame (0, 0, 0.5); the board at
  // (0.1, 0, 0) in shelf_frame.
  const Obstacle& board = named(dut, "board");
  ASSERT_TRUE(std::holds_alternative<Box>(board.shape));
  expectPose(board.base_T_shape, {0.6, 0.1, 0.5}, rotZ(M_PI / 2), "board");
}

TEST(ReadMoveItSceneTest, APlaneBecomesATenMetreSlabUnderIt) {
  const ImportedScene dut = readMoveItScene(kData + "frames_scene.yaml", "base_link");
  for (const char* name : {"floor", "wall"}) {
    const Obstacle& slab = named(dut, name);
    ASSERT_TRUE(std::holds_alternative<Box>(slab.shape)) << name;
    EXPECT_LT((std::get<Box>(slab.shape).size_m - Eigen::Vector3d(10.0, 10.0, 0.01)).norm(), 1e-12)
        << name;
  }
  // The floor z = 0: top face at z = 0, so the centre 5 mm below.
  const Obstacle& floor = named(dut, "floor");
  EXPECT_LT((floor.base_T_shape.translation() - Eigen::Vector3d(0, 0, -0.005)).norm(), 1e-12);
  EXPECT_LT(
      (floor.base_T_shape.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(),
      1e-12);
  // The wall 2 x - 2 = 0 (x = 1, normal +x), moved along itself: its box's z axis is +x, the
  // centre 5 mm behind the plane at the point nearest the base.
  const Obstacle& wall = named(dut, "wall");
  EXPECT_LT((wall.base_T_shape.translation() - Eigen::Vector3d(0.995, 0, 0)).norm(), 1e-12)
      << wall.base_T_shape.translation().transpose();
  EXPECT_LT(
      (wall.base_T_shape.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(),
      1e-12);
}

TEST(ReadMoveItSceneTest, AMeshByResourcePathIsLoadedScaledAndPlaced) {
  const ImportedScene dut = readMoveItScene(kData + "frames_scene.yaml", "base_link");
  const Obstacle& block = named(dut, "block");
  ASSERT_TRUE(std::holds_alternative<Mesh>(block.shape));
  const TriangleMesh& mesh = *std::get<Mesh>(block.shape).mesh;
  EXPECT_EQ(mesh.faces.size(), 12u);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Vector3d& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // block.obj is 0.1 x 0.2 x 0.3 from the origin; dimensions [2, 1, 0.5] scale it.
  EXPECT_LT(lo.norm(), 1e-6) << lo.transpose();
  EXPECT_LT((hi - Eigen::Vector3d(0.2, 0.2, 0.15)).norm(), 1e-6) << hi.transpose();
  expectPose(block.base_T_shape, {0.3, -0.4, 0.1}, Eigen::Matrix3d::Identity(), "block");
}

TEST(ReadMoveItSceneTest, IgnoredFieldsAreNamedInOneWarningLine) {
  ImportedScene dut;
  const std::string log =
      logOf([&] { dut = readMoveItScene(kData + "frames_scene.yaml", "base_link"); });
  const std::vector<std::string> expected{"foo", "world/collision_objects/0/bar", "link_padding",
                                          "robot_state/multi_dof_joint_state"};
  EXPECT_EQ(dut.ignored_fields, expected);
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  EXPECT_TRUE(hasSubstr(log,
                        "frames_scene.yaml: ignored fields: foo, world/collision_objects/0/bar, "
                        "link_padding (links are not padded), "
                        "robot_state/multi_dof_joint_state ('virtual_joint' not at the "
                        "identity"));
  // Harmless: link_scale 1, subframes, the object type, robot_state/joint_state, is_diff.
  EXPECT_FALSE(hasSubstr(log, "link_scale"));
  EXPECT_FALSE(hasSubstr(log, "subframe"));

  const std::string quiet =
      logOf([&] { (void)readMoveItScene(kData + "mbm_rows_scene.yaml", "base_link"); });
  EXPECT_EQ(quiet, "");
}

TEST(ImportMoveItTest, TheIgnoredFieldsAreStoredWithTheScene) {
  TempDir dir;
  db::Database db = db::Database::open(dir.file("ignored.db"));
  ImportOptions options;
  options.points = 64;
  const int64_t id = importMoveIt(db, kData + "frames_scene.yaml", kData + "ur5e_request.yaml",
                                  fmp::test::ur5e(), options);
  const Scene scene = loadScene(db, id);
  EXPECT_EQ(scene.metadata["source"]["ignored_fields"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"foo", "world/collision_objects/0/bar", "link_padding",
                                      "robot_state/multi_dof_joint_state"}));
  EXPECT_EQ(scene.obstacles.size(), 4u);  // board, floor, wall, block
}

TEST(ReadMoveItSceneTest, OctomapColoursAndUnknownKeysAtEveryLevelAreNamed) {
  TempDir dir;
  std::ofstream(dir.file("s.yaml")) << R"(object_colors: [{id: can, color: [1, 0, 0, 1]}]
allowed_collision_matrix: {entry_names: [], entry_values: [], extra: 1}
robot_state:
  attached_collision_objects:
    - link_name: tool0
      grip: 3
      object:
        id: can
        colour: red
        primitives: [{type: sphere, dimensions: [0.03]}]
world:
  octomap: {header: {frame_id: world}, octomap: {binary: true, id: OcTree, resolution: 0.02, data: "78DA"}}
  collision_objects:
    - id: part
      meshes:
        - resource: )" << kData << R"(block.obj
          colour: blue
  weather: sunny
)";
  const ImportedScene dut = readMoveItScene(dir.file("s.yaml"), "base_link");
  const std::vector<std::string> expected{"world/weather",
                                          "world/collision_objects/0/meshes/0/colour",
                                          "robot_state/attached_collision_objects/0/grip",
                                          "robot_state/attached_collision_objects/0/object/colour",
                                          "allowed_collision_matrix/extra",
                                          "object_colors",
                                          "world/octomap"};
  EXPECT_EQ(dut.ignored_fields, expected);
}

TEST(ReadMoveItSceneTest, ResourcePathsResolveAsFilePackageOrRelative) {
  TempDir dir;
  fs::create_directories(dir.path() / "pkgs" / "my_meshes" / "meshes");
  fs::create_directories(dir.path() / "my_set" / "family");
  fs::copy_file(kData + "block.obj", dir.path() / "pkgs" / "my_meshes" / "meshes" / "b.obj");
  fs::copy_file(kData + "block.obj", dir.path() / "my_set" / "b.obj");
  auto scene = [](const std::string& resource) {
    return "world:\n  collision_objects:\n    - id: part\n      meshes:\n        - resource: " +
           resource + "\n";
  };
  auto vertices = [](const ImportedScene& s) {
    return std::get<Mesh>(s.obstacles.at(0).shape).mesh->vertices.size();
  };
  // package:// through the given package paths.
  std::ofstream(dir.file("pkg.yaml")) << scene("package://my_meshes/meshes/b.obj");
  EXPECT_GT(vertices(readMoveItScene(dir.file("pkg.yaml"), "base_link",
                                     {(dir.path() / "pkgs").string()})),
            0u);
  const std::string unresolved =
      errorMessage([&] { readMoveItScene(dir.file("pkg.yaml"), "base_link"); });
  EXPECT_TRUE(hasSubstr(unresolved, dir.file("pkg.yaml") + ":5: world/collision_objects/0/meshes/0/"
                                                           "resource: cannot load the mesh "
                                                           "'package://my_meshes/meshes/b.obj'"))
      << unresolved;
  // package://NAME where NAME is a folder above the YAML file.
  std::ofstream((dir.path() / "my_set" / "family" / "s.yaml").string())
      << scene("package://my_set/b.obj");
  EXPECT_GT(vertices(readMoveItScene((dir.path() / "my_set" / "family" / "s.yaml").string())), 0u);
  // file:// is absolute; a plain path is relative to the YAML file's folder.
  std::ofstream(dir.file("file.yaml")) << scene("file://" + kData + "block.obj");
  EXPECT_GT(vertices(readMoveItScene(dir.file("file.yaml"))), 0u);
  std::ofstream(dir.file("rel.yaml")) << scene("my_set/b.obj");
  EXPECT_GT(vertices(readMoveItScene(dir.file("rel.yaml"))), 0u);
  std::ofstream(dir.file("missing.yaml")) << scene("my_set/nothing.stl");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { readMoveItScene(dir.file("missing.yaml")); }),
                        "resource: cannot load the mesh 'my_set/nothing.stl': no such file " +
                            (dir.path() / "my_set" / "nothing.stl").string()));
  std::ofstream(dir.file("http.yaml")) << scene("https://example.org/b.stl");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { readMoveItScene(dir.file("http.yaml")); }),
                        "the scheme 'https://' is not supported"));
}

TEST(ReadMoveItSceneTest, BrokenResourceNamesFileFieldAndValue) {
  const std::string path = kData + "broken_resource.yaml";
  const std::string message = errorMessage([&] { readMoveItScene(path, "base_link"); });
  EXPECT_TRUE(hasSubstr(message, path + ":7: world/collision_objects/0/meshes/0/resource"))
      << message;
  EXPECT_TRUE(hasSubstr(message, "'package://no_such_package/meshes/bracket.stl'"));
  EXPECT_TRUE(hasSubstr(message, "package 'no_such_package' has no file 'meshes/bracket.stl'"));
}

TEST(ReadMoveItSceneTest, FixedFramesFmpCannotHonourAreRefused) {
  TempDir dir;
  const std::string object = R"(world:
  collision_objects:
    - id: shelf
      header: {frame_id: camera_link}
      primitives: [{type: box, dimensions: [0.3, 0.6, 0.02]}]
)";
  // The base moved away from world: fmp takes them to be one frame.
  std::ofstream(dir.file("moved.yaml")) << R"(fixed_frame_transforms:
  - header: {frame_id: world}
    child_frame_id: base_link
    transform: {translation: [0.0, 0.0, 0.3], rotation: [0, 0, 0, 1]}
)";
  const std::string moved =
      errorMessage([&] { readMoveItScene(dir.file("moved.yaml"), "base_link"); });
  EXPECT_TRUE(hasSubstr(moved,
                        "moved.yaml:4: fixed_frame_transforms/0/transform: 'world' -> "
                        "'base_link' is {translation: [0.0, 0.0, 0.3]"))
      << moved;
  EXPECT_TRUE(hasSubstr(moved, "must be the identity"));
  // An identity one is fine, and so is a chain to world in any order.
  std::ofstream(dir.file("identity.yaml")) << object << R"(fixed_frame_transforms:
  - {header: {frame_id: mount}, child_frame_id: camera_link, transform: {translation: [0, 0, 0.1]}}
  - {header: {frame_id: base_link}, child_frame_id: world}
  - {child_frame_id: mount, transform: {translation: [1, 0, 0]}}
)";
  const ImportedScene dut = readMoveItScene(dir.file("identity.yaml"), "base_link");
  expectPose(dut.obstacles.at(0).base_T_shape, {1, 0, 0.1}, Eigen::Matrix3d::Identity(), "shelf");
  // A frame whose chain never reaches world.
  std::ofstream(dir.file("loose.yaml")) << object << R"(fixed_frame_transforms:
  - {header: {frame_id: odom}, child_frame_id: camera_link}
)";
  const std::string loose =
      errorMessage([&] { readMoveItScene(dir.file("loose.yaml"), "base_link"); });
  EXPECT_TRUE(hasSubstr(loose,
                        "world/collision_objects/0/header/frame_id: object 'shelf' is in "
                        "frame 'camera_link'"))
      << loose;
  EXPECT_TRUE(hasSubstr(loose,
                        "fixed_frame_transforms/0 gives it relative to a frame that no "
                        "transform connects to world"));
}

TEST(ReadMoveItSceneTest, BadPlanesAreRefusedNamingTheField) {
  TempDir dir;
  std::ofstream(dir.file("p.yaml")) << R"(world:
  collision_objects:
    - id: floor
      planes: [{coef: [0, 0, 0, 1]}]
)";
  EXPECT_TRUE(hasSubstr(errorMessage([&] { readMoveItScene(dir.file("p.yaml")); }),
                        "world/collision_objects/0/planes/0/coef: expected a plane normal (a, b, "
                        "c) that is not zero, got [0, 0, 0, 1]"));
  std::ofstream(dir.file("q.yaml")) << R"(world:
  collision_objects:
    - id: floor
      planes: [{coef: [0, 0, 1]}]
)";
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { readMoveItScene(dir.file("q.yaml")); }),
                "planes/0/coef: expected 4 plane coefficients [a, b, c, d], got [0, 0, 1]"));
}

}  // namespace
}  // namespace fmp::generator
