// Tests of scene export (glTF/OBJ/PLY read back with assimp) and MoveIt / mesh import.
#include "fmp/generator/scene_io.h"

#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <assimp/Importer.hpp>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "common/fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/tessellate.h"
#include "fmp/db/database.h"
#include "fmp/generator/point_cloud.h"

namespace fmp::generator {
namespace {

const std::string kData = std::string(FMP_TEST_DATA_DIR) + "/moveit/";

std::string ur5eUrdf() { return std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf"; }

/// A fresh directory under the system temp dir, removed when the object dies.
using fmp::test::TempDir;

using fmp::test::errorMessage;
using fmp::test::hasSubstr;

int64_t count(db::Database& db, const std::string& table) {
  db::Statement st = db.prepare("SELECT count(*) FROM " + table);
  EXPECT_TRUE(st.step());
  return st.columnInt64(0);
}

void expectPose(const Eigen::Isometry3d& actual, const Eigen::Vector3d& t, const Eigen::Matrix3d& r,
                const std::string& what) {
  EXPECT_LT((actual.translation() - t).norm(), 1e-9)
      << what << " translation " << actual.translation().transpose();
  EXPECT_LT((actual.linear() - r).norm(), 1e-9) << what << " rotation\n" << actual.linear();
}

Eigen::Matrix3d rot(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

struct Bounds {
  Eigen::Vector3d min{Eigen::Vector3d::Constant(1e300)};
  Eigen::Vector3d max{Eigen::Vector3d::Constant(-1e300)};
  void add(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
};

Bounds bounds(const TriangleMesh& mesh) {
  Bounds b;
  for (const Eigen::Vector3d& v : mesh.vertices) b.add(v);
  return b;
}

Bounds bounds(const aiMesh& mesh, const aiMatrix4x4& transform = aiMatrix4x4()) {
  Bounds b;
  for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
    const aiVector3D p = transform * mesh.mVertices[i];
    b.add(Eigen::Vector3d(p.x, p.y, p.z));
  }
  return b;
}

/// Triangle corners with distinct (position, face normal) in float, as the glTF exporter keeps
/// them.
size_t distinctCorners(const TriangleMesh& mesh) {
  std::set<std::array<float, 6>> corners;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3d n = (mesh.vertices[static_cast<size_t>(f[1])] - a)
                                  .cross(mesh.vertices[static_cast<size_t>(f[2])] - a)
                                  .normalized();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f p = mesh.vertices[static_cast<size_t>(f[k])].cast<float>();
      const Eigen::Vector3f nf = n.cast<float>();
      corners.insert({p.x(), p.y(), p.z(), nf.x(), nf.y(), nf.z()});
    }
  }
  return corners.size();
}

const aiNode* findNode(const aiNode* node, const std::string& name) {
  if (name == node->mName.C_Str()) return node;
  for (unsigned c = 0; c < node->mNumChildren; ++c) {
    if (const aiNode* found = findNode(node->mChildren[c], name)) return found;
  }
  return nullptr;
}

// ------------------------------------------------------------------------------------------
// MoveIt planning scene

TEST(ReadMoveItSceneTest, FixtureGivesTheExpectedObstaclesWithComposedPoses) {
  const ImportedScene dut = readMoveItScene(kData + "tabletop_scene.yaml", "base_link");
  EXPECT_EQ(dut.name, "tabletop_fixture");
  EXPECT_EQ(dut.frame, "base_link");
  ASSERT_EQ(dut.obstacles.size(), 4u);

  const Obstacle& table = dut.obstacles[0];
  EXPECT_EQ(table.name, "table");
  ASSERT_TRUE(std::holds_alternative<Box>(table.shape));
  EXPECT_LT((std::get<Box>(table.shape).size_m - Eigen::Vector3d(0.8, 1.2, 0.1)).norm(), 1e-12);
  expectPose(table.base_T_shape, {0.6, 0.0, -0.05}, Eigen::Matrix3d::Identity(), "table");

  // dimensions [0.2, 0.04] are [height, radius]; object pose (90 deg about z) * primitive pose.
  const Obstacle& can = dut.obstacles[1];
  EXPECT_EQ(can.name, "can");
  ASSERT_TRUE(std::holds_alternative<Cylinder>(can.shape));
  EXPECT_DOUBLE_EQ(std::get<Cylinder>(can.shape).length_m, 0.2);
  EXPECT_DOUBLE_EQ(std::get<Cylinder>(can.shape).radius_m, 0.04);
  expectPose(can.base_T_shape, {0.5, 0.3, 0.1}, rot(M_PI / 2, Eigen::Vector3d::UnitZ()), "can");

  const Obstacle& ball = dut.obstacles[2];
  EXPECT_EQ(ball.name, "ball");
  ASSERT_TRUE(std::holds_alternative<Sphere>(ball.shape));
  EXPECT_DOUBLE_EQ(std::get<Sphere>(ball.shape).radius_m, 0.05);
  expectPose(ball.base_T_shape, {0.45, -0.25, 0.05}, Eigen::Matrix3d::Identity(), "ball");

  const Obstacle& wedge = dut.obstacles[3];
  EXPECT_EQ(wedge.name, "wedge");
  ASSERT_TRUE(std::holds_alternative<Mesh>(wedge.shape));
  const TriangleMesh& m = *std::get<Mesh>(wedge.shape).mesh;
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(m.vertices[3], Eigen::Vector3d(0.0, 0.0, 0.1));
  EXPECT_EQ(m.faces[3], Eigen::Vector3i(1, 2, 3));
  expectPose(wedge.base_T_shape, {0.7, -0.1, 0.12}, rot(M_PI, Eigen::Vector3d::UnitX()), "wedge");
}

TEST(ReadMoveItSceneTest, BrokenFixturesNameFileFieldAndValue) {
  struct Case {
    const char* file;
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"broken_type.yaml",
       {"world/collision_objects/0/primitives/0/type", "'pyramid'", "box, sphere or cylinder"}},
      {"broken_cone.yaml", {"world/collision_objects/0/primitives/0/type", "cone", "'4'"}},
      {"broken_dimensions.yaml",
       {"world/collision_objects/0/primitives/0/dimensions", "expected 3 numbers",
        "for a box, got 2"}},
      {"broken_frame.yaml",
       {"world/collision_objects/0/header/frame_id", "'shelf'", "'camera_link'", "'base_link'"}},
  };
  for (const Case& c : cases) {
    const std::string path = kData + c.file;
    const std::string message = errorMessage([&] { readMoveItScene(path, "base_link"); });
    EXPECT_TRUE(hasSubstr(message, path)) << c.file;
    for (const std::string& part : c.parts) EXPECT_TRUE(hasSubstr(message, part)) << c.file;
  }
}

TEST(ReadMoveItSceneTest, MissingFileIsAnError) {
  EXPECT_TRUE(hasSubstr(errorMessage([] { readMoveItScene(kData + "nope.yaml"); }),
                        "nope.yaml: file not found"));
}

// ------------------------------------------------------------------------------------------
// MotionPlanRequest

TEST(ReadMoveItRequestTest, JointsAreMatchedByNameIntoChainOrder) {
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  const ImportedRequest dut = readMoveItRequest(kData + "ur5e_request.yaml", robot);
  Eigen::VectorXd start(6), goal(6);
  start << 0.1, -1.2, 1.3, -1.5, -M_PI / 2, 0.25;
  goal << -0.8, -1.0, 1.6, -2.1, -M_PI / 2, 0.5;
  EXPECT_EQ(dut.start, start);
  EXPECT_EQ(dut.goal, goal);
}

TEST(ReadMoveItRequestTest, UnknownAndMissingJointsAreErrors) {
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  const std::string unknown = kData + "broken_request_joint.yaml";
  const std::string m1 = errorMessage([&] { readMoveItRequest(unknown, robot); });
  EXPECT_TRUE(hasSubstr(m1, unknown));
  EXPECT_TRUE(hasSubstr(m1, "start_state/joint_state/name/6"));
  EXPECT_TRUE(hasSubstr(m1, "unknown joint 'gripper_finger_joint'"));

  const std::string missing = kData + "broken_request_missing.yaml";
  const std::string m2 = errorMessage([&] { readMoveItRequest(missing, robot); });
  EXPECT_TRUE(hasSubstr(m2, missing));
  EXPECT_TRUE(hasSubstr(m2, "goal_constraints/0/joint_constraints"));
  EXPECT_TRUE(hasSubstr(m2, "missing chain joint 'wrist_3_joint'"));
}

TEST(ReadMoveItRequestTest, OutOfLimitValuesAreRejected) {
  TempDir dir;
  const std::string path = dir.file("far.yaml");
  std::ofstream(path)
      << "start_state:\n  joint_state:\n    name: [shoulder_pan_joint, shoulder_lift_joint, "
         "elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]\n"
         "    position: [0, 0, 4.0, 0, 0, 0]\n"
         "goal_constraints:\n  - joint_constraints:\n"
         "      - {joint_name: shoulder_pan_joint, position: 0}\n"
         "      - {joint_name: shoulder_lift_joint, position: 0}\n"
         "      - {joint_name: elbow_joint, position: 0}\n"
         "      - {joint_name: wrist_1_joint, position: 0}\n"
         "      - {joint_name: wrist_2_joint, position: 0}\n"
         "      - {joint_name: wrist_3_joint, position: 0}\n";
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  const std::string message = errorMessage([&] { readMoveItRequest(path, robot); });
  EXPECT_TRUE(hasSubstr(message, path + ": start_state"));
  EXPECT_TRUE(hasSubstr(message, "elbow_joint"));
}

// ------------------------------------------------------------------------------------------
// Importers

TEST(ImportMoveItTest, WritesOneRunSceneProblemAndRobot) {
  TempDir dir;
  db::Database db = db::Database::open(dir.file("import.db"));
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  ImportOptions options;
  options.points = 500;
  const std::string scene_yaml = kData + "tabletop_scene.yaml";
  const int64_t scene_id =
      importMoveIt(db, scene_yaml, kData + "ur5e_request.yaml", robot, options);

  EXPECT_EQ(count(db, "runs"), 1);
  EXPECT_EQ(count(db, "scenes"), 1);
  EXPECT_EQ(count(db, "problems"), 1);
  EXPECT_EQ(count(db, "robots"), 1);
  db::Statement run =
      db.prepare("SELECT kind, status, settings_json, ended_at IS NOT NULL FROM runs");
  ASSERT_TRUE(run.step());
  EXPECT_EQ(run.columnText(0), "import");
  EXPECT_EQ(run.columnText(1), "done");
  EXPECT_TRUE(hasSubstr(run.columnText(2), scene_yaml));
  EXPECT_TRUE(hasSubstr(run.columnText(2), "ur5e_request.yaml"));
  EXPECT_EQ(run.columnInt64(3), 1);

  const Scene scene = loadScene(db, scene_id);
  EXPECT_EQ(scene.family, "imported");
  ASSERT_EQ(scene.obstacles.size(), 4u);
  EXPECT_EQ(scene.points.size(), 500u);
  EXPECT_EQ(scene.mesh.faces.size(),
            obstaclesMesh(readMoveItScene(scene_yaml, "base_link").obstacles).faces.size());
  EXPECT_EQ(scene.metadata["source"]["scene_yaml"], scene_yaml);

  db::Statement pid = db.prepare("SELECT id FROM problems");
  ASSERT_TRUE(pid.step());
  const Problem problem = loadProblem(db, pid.columnInt64(0));
  EXPECT_EQ(problem.scene_id, scene_id);
  EXPECT_EQ(problem.split, "heldout");
  EXPECT_EQ(problem.start_kind, "imported");
  EXPECT_EQ(problem.target_region, "imported");
  const ImportedRequest request = readMoveItRequest(kData + "ur5e_request.yaml", robot);
  EXPECT_EQ(problem.start, request.start);
  EXPECT_EQ(problem.goal, request.goal);
  KinematicsData data(robot);
  forwardKinematics(robot, data, request.goal);
  EXPECT_LT((problem.goal_pose.matrix() - endEffectorPose(robot, data).matrix()).norm(), 1e-12);
}

TEST(ImportMoveItTest, FailingImportWritesNothing) {
  TempDir dir;
  db::Database db = db::Database::open(dir.file("import.db"));
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  const std::string message = errorMessage([&] {
    importMoveIt(db, kData + "tabletop_scene.yaml", kData + "broken_request_joint.yaml", robot, {});
  });
  EXPECT_TRUE(hasSubstr(message, "gripper_finger_joint"));
  const std::string bad_split = errorMessage([&] {
    ImportOptions options;
    options.split = "test";
    importMoveIt(db, kData + "tabletop_scene.yaml", "", robot, options);
  });
  EXPECT_TRUE(hasSubstr(bad_split, "split: expected train, val or heldout, got 'test'"));
  for (const char* table : {"runs", "scenes", "problems", "robots"})
    EXPECT_EQ(count(db, table), 0) << table;
}

TEST(ImportMoveItTest, SameSeedGivesSamePoints) {
  TempDir dir;
  db::Database db = db::Database::open(dir.file("import.db"));
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  ImportOptions options;
  options.points = 64;
  const int64_t a = importMoveIt(db, kData + "tabletop_scene.yaml", "", robot, options);
  const int64_t b = importMoveIt(db, kData + "tabletop_scene.yaml", "", robot, options);
  EXPECT_EQ(loadScene(db, a).points, loadScene(db, b).points);
  EXPECT_EQ(count(db, "problems"), 0);
  EXPECT_EQ(count(db, "runs"), 2);
}

/// A PlanningScene whose one box encloses the robot's base: every configuration collides.
const char* kCageScene = R"(name: cage
world:
  collision_objects:
    - id: cage
      header: {frame_id: base_link}
      primitives:
        - {type: box, dimensions: [0.3, 0.3, 0.3]}
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.1}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
)";

/// A MotionBenchMaker-layout set: table/ with a valid and a colliding problem, shelf/ with a
/// valid one (other scene bytes) and one whose request names a joint the UR5e lacks.
std::string writeMoveItSet(const TempDir& dir) {
  namespace fs = std::filesystem;
  const fs::path root = dir.file("set");
  fs::create_directories(root / "table");
  fs::create_directories(root / "shelf");
  fs::copy_file(kData + "tabletop_scene.yaml", root / "table" / "scene0001.yaml");
  fs::copy_file(kData + "ur5e_request.yaml", root / "table" / "request0001.yaml");
  std::ofstream(root / "table" / "scene0002.yaml") << kCageScene;
  fs::copy_file(kData + "ur5e_request.yaml", root / "table" / "request0002.yaml");
  {
    std::ifstream in(kData + "tabletop_scene.yaml");
    std::ofstream out(root / "shelf" / "scene0001.yaml");
    out << "# another scene\n" << in.rdbuf();
  }
  fs::copy_file(kData + "ur5e_request.yaml", root / "shelf" / "request0001.yaml");
  fs::copy_file(kData + "tabletop_scene.yaml", root / "shelf" / "scene0002.yaml");
  fs::copy_file(kData + "broken_request_joint.yaml", root / "shelf" / "request0002.yaml");
  std::ofstream(root / "notes.txt") << "not a problem\n";
  return root.string();
}

TEST(ImportMoveItSetTest, FamiliesFromFoldersInvalidKeptRejectedNamedAndASecondCallImportsNothing) {
  TempDir dir;
  const std::string set = writeMoveItSet(dir);
  const std::vector<MoveItPair> pairs = findMoveItPairs(set, "");
  ASSERT_EQ(pairs.size(), 4u);
  EXPECT_EQ(pairs[0].family, "shelf");  // families sorted, then numbers
  EXPECT_EQ(pairs[0].number, "0001");
  EXPECT_EQ(pairs[3].family, "table");
  EXPECT_EQ(pairs[3].number, "0002");

  db::Database db = db::Database::open(dir.file("set.db"));
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  MoveItSetOptions options;
  options.import.points = 64;
  int calls = 0;
  const MoveItSetReport r = importMoveItSet(db, set, robot, options, [&](int done, int total) {
    EXPECT_EQ(done, ++calls);
    EXPECT_EQ(total, 4);
  });
  EXPECT_EQ(r.pairs, 4);
  EXPECT_EQ(r.imported, 3);
  EXPECT_EQ(r.invalid, 1);
  EXPECT_EQ(r.invalid_skipped, 0);
  EXPECT_EQ(r.rejected, 1);
  EXPECT_EQ(count(db, "problems"), 3);
  EXPECT_EQ(count(db, "runs"), 1);
  ASSERT_EQ(r.messages.size(), 2u);
  EXPECT_TRUE(hasSubstr(r.messages[0], "shelf/request0002.yaml")) << r.messages[0];
  EXPECT_TRUE(hasSubstr(r.messages[0], "gripper_finger_joint")) << r.messages[0];
  EXPECT_TRUE(
      hasSubstr(r.messages[1], "table/request0002.yaml: in collision (kept): start: link '"))
      << r.messages[1];
  EXPECT_TRUE(hasSubstr(r.messages[1], "with object 'cage'")) << r.messages[1];
  db::Statement families = db.prepare(
      "SELECT p.family, count(*), sum(json_extract(s.metadata_json, "
      "'$.request.goal_in_collision')) FROM problems p "
      "JOIN scenes s ON s.id = p.scene_id GROUP BY p.family ORDER BY p.family");
  ASSERT_TRUE(families.step());
  EXPECT_EQ(families.columnText(0), "shelf");
  EXPECT_EQ(families.columnInt64(1), 1);
  ASSERT_TRUE(families.step());
  EXPECT_EQ(families.columnText(0), "table");
  EXPECT_EQ(families.columnInt64(1), 2);
  EXPECT_EQ(families.columnInt64(2), 1);

  const MoveItSetReport again = importMoveItSet(db, set, robot, options);
  EXPECT_EQ(again.already, 3);
  EXPECT_EQ(again.imported, 0);
  EXPECT_EQ(again.rejected, 1);
  EXPECT_EQ(count(db, "problems"), 3);
}

TEST(ImportMoveItSetTest, SkipLeavesInvalidProblemsOutAndAKilledImportResumesToTheSameRows) {
  TempDir dir;
  const std::string set = writeMoveItSet(dir);
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  MoveItSetOptions options;
  options.import.points = 64;
  options.invalid = InvalidProblems::Skip;
  {
    db::Database db = db::Database::open(dir.file("skip.db"));
    const MoveItSetReport r = importMoveItSet(db, set, robot, options);
    EXPECT_EQ(r.imported, 2);
    EXPECT_EQ(r.invalid_skipped, 1);
    EXPECT_EQ(count(db, "problems"), 2);
    EXPECT_EQ(count(db, "scenes"), 2);
  }
  // Killed after the second pair: two rows stay, the rerun adds exactly the missing one.
  options.invalid = InvalidProblems::Keep;
  db::Database db = db::Database::open(dir.file("resume.db"));
  EXPECT_THROW(importMoveItSet(db, set, robot, options,
                               [](int done, int) {
                                 if (done == 2) throw std::runtime_error("killed");
                               }),
               std::runtime_error);
  EXPECT_EQ(count(db, "problems"), 1);  // shelf/0001 imported, shelf/0002 rejected
  const MoveItSetReport resumed = importMoveItSet(db, set, robot, options);
  EXPECT_EQ(resumed.already, 1);
  EXPECT_EQ(resumed.imported, 2);
  EXPECT_EQ(count(db, "problems"), 3);
  EXPECT_EQ(count(db, "scenes"), 3);

  // A flat folder: the family is the folder's name unless one is given.
  const std::vector<MoveItPair> flat = findMoveItPairs(set + "/table", "");
  ASSERT_EQ(flat.size(), 2u);
  EXPECT_EQ(flat[0].family, "table");
  EXPECT_EQ(findMoveItPairs(set + "/table", "bench")[1].family, "bench");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { findMoveItPairs(dir.file("set.db-missing"), ""); }),
                        "not a folder"));
  std::filesystem::remove(set + "/table/request0002.yaml");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { findMoveItPairs(set, ""); }),
                        "table/scene0002.yaml: no request0002.yaml beside it"));
}

/// A MotionPlanRequest whose goal is the tip pose `goal` (position + orientation constraints
/// on `link`, `offset` in the link frame), starting where ur5e_request.yaml starts.
std::string poseRequest(const Eigen::Isometry3d& goal, const std::string& link,
                        const Eigen::Vector3d& offset, const std::string& orientation_link) {
  const Eigen::Vector3d target = goal * offset;
  const Eigen::Quaterniond q(goal.linear());
  std::ostringstream s;
  s.precision(17);
  s << "start_state:\n  joint_state:\n    name: [shoulder_pan_joint, shoulder_lift_joint, "
       "elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]\n"
    << "    position: [0.1, -1.2, 1.3, -1.5, -1.5707963267948966, 0.25]\n"
    << "goal_constraints:\n  - name: pose_goal\n    position_constraints:\n      - link_name: "
    << link << "\n        target_point_offset: {x: " << offset.x() << ", y: " << offset.y()
    << ", z: " << offset.z() << "}\n"
    << "        constraint_region:\n          primitives: [{type: sphere, dimensions: [0.001]}]\n"
    << "          primitive_poses: [{position: {x: " << target.x() << ", y: " << target.y()
    << ", z: " << target.z() << "}}]\n"
    << "    orientation_constraints:\n      - link_name: " << orientation_link
    << "\n        orientation: {x: " << q.x() << ", y: " << q.y() << ", z: " << q.z()
    << ", w: " << q.w() << "}\n"
    << "        absolute_x_axis_tolerance: 0.01\n        absolute_y_axis_tolerance: 0.01\n        "
       "absolute_z_axis_tolerance: 0.01\n";
  return s.str();
}

TEST(ImportMoveItTest, APoseGoalIsSolvedByIkAndItsPoseIsTheProblemsGoalPose) {
  TempDir dir;
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  const ImportedRequest joints = readMoveItRequest(kData + "ur5e_request.yaml", robot);
  KinematicsData data(robot);
  forwardKinematics(robot, data, joints.goal);
  const Eigen::Isometry3d goal = endEffectorPose(robot, data);
  const std::string tip = robot.links()[static_cast<size_t>(robot.tipLink())].name;
  std::ofstream(dir.file("pose.yaml")) << poseRequest(goal, tip, Eigen::Vector3d(0, 0, 0.1), tip);

  const ImportedRequest r = readMoveItRequest(dir.file("pose.yaml"), robot);
  ASSERT_TRUE(r.goal_pose.has_value());
  EXPECT_LT((r.goal_pose->matrix() - goal.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  forwardKinematics(robot, data, r.goal);
  EXPECT_LT((endEffectorPose(robot, data).translation() - goal.translation()).norm(), 2e-4);

  db::Database db = db::Database::open(dir.file("pose.db"));
  ImportOptions options;
  options.points = 64;
  importMoveIt(db, kData + "tabletop_scene.yaml", dir.file("pose.yaml"), robot, options);
  const Problem p = loadProblem(db, 1);
  EXPECT_LT((p.goal_pose.matrix() - goal.matrix()).cwiseAbs().maxCoeff(),
            1e-9);  // SR is measured against the asked pose
  EXPECT_EQ(loadScene(db, 1).metadata["request"]["goal"], "pose");
  // How the goal configuration was chosen among the pose's IK solutions (a UR5e has up to 8):
  // the collision-free one closest to the start, recorded with the scene.
  const nlohmann::json ik = loadScene(db, 1).metadata["request"]["ik"];
  EXPECT_EQ(ik["rule"], "closest valid to the reference");
  EXPECT_TRUE(ik["chosen_valid"].get<bool>());
  EXPECT_GE(ik["solutions"].get<int>(), 2);
  EXPECT_NEAR(ik["distance_rad"].get<double>(), (p.goal - p.start).norm(), 1e-9);

  std::ofstream(dir.file("mixed.yaml"))
      << poseRequest(goal, tip, Eigen::Vector3d::Zero(), "forearm_link");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { readMoveItRequest(dir.file("mixed.yaml"), robot); }),
                        "goal_constraints/0/orientation_constraints/0/link_name: expected the "
                        "position constraint's link '" +
                            tip + "', got 'forearm_link'"));
  std::ofstream(dir.file("base.yaml"))
      << poseRequest(goal, "forearm_link", Eigen::Vector3d::Zero(), "forearm_link");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { readMoveItRequest(dir.file("base.yaml"), robot); }),
                        "link 'forearm_link' does not move with the tip"));
}

TEST(ImportMoveItTest, TheAllowedCollisionMatrixLetsTheBaseTouchItsMountPlate) {
  TempDir dir;
  const std::string plate = R"(name: mounted
world:
  collision_objects:
    - id: mount
      header: {frame_id: base_link}
      primitives: [{type: box, dimensions: [0.3, 0.3, 0.02]}]
      primitive_poses: [{position: {x: 0, y: 0, z: 0.02}}]
)";
  const std::string acm = R"(allowed_collision_matrix:
  entry_names: [base_link, mount, shoulder_link, ghost]
  entry_values:
    - enabled: [false, true, false, true]
    - enabled: [true, false, false, false]
    - enabled: [false, false, false, false]
    - enabled: [true, false, false, false]
)";
  std::ofstream(dir.file("plain.yaml")) << plate;
  std::ofstream(dir.file("acm.yaml")) << plate << acm;
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  ImportOptions options;
  options.points = 64;
  db::Database db = db::Database::open(dir.file("acm.db"));
  importMoveIt(db, dir.file("plain.yaml"), kData + "ur5e_request.yaml", robot, options);
  importMoveIt(db, dir.file("acm.yaml"), kData + "ur5e_request.yaml", robot, options);
  const Scene plain = loadScene(db, 1);
  const Scene allowed = loadScene(db, 2);
  EXPECT_TRUE(plain.metadata["request"]["start_in_collision"].get<bool>());
  EXPECT_FALSE(allowed.metadata["request"]["start_in_collision"].get<bool>());
  ASSERT_EQ(allowed.obstacles.size(), 1u);
  EXPECT_EQ(allowed.obstacles[0].allowed_links,
            std::vector<std::string>{"base_link"});  // stored with the scene
  EXPECT_TRUE(plain.obstacles[0].allowed_links.empty());

  const ImportedScene read = readMoveItScene(dir.file("acm.yaml"), "base_link");
  EXPECT_EQ(read.allowed_pairs.size(), 2u);
  ImportedScene copy = read;
  EXPECT_EQ(allowMoveItContacts(copy, robot), std::vector<std::string>{"ghost"});

  std::ofstream(dir.file("bad.yaml"))
      << plate << "allowed_collision_matrix:\n  entry_names: [base_link, mount]\n"
      << "  entry_values:\n    - enabled: [false, true]\n    - enabled: [true]\n";
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { readMoveItScene(dir.file("bad.yaml"), "base_link"); }),
                "allowed_collision_matrix/entry_values/1/enabled: expected 2 values, got [true]"));
}

TEST(ImportMoveItTest, AHeldObjectIsStoredOnItsLinkAndRoundTrips) {
  TempDir dir;
  std::ofstream(dir.file("held.yaml")) << R"(name: held
world:
  collision_objects:
    - id: wall
      header: {frame_id: base_link}
      primitives: [{type: box, dimensions: [0.05, 2.0, 2.0]}]
      primitive_poses: [{position: {x: -1.2, y: 0, z: 0.5}}]
robot_state:
  attached_collision_objects:
    - link_name: tool0
      object:
        id: can
        header: {frame_id: tool0}
        primitives: [{type: cylinder, dimensions: [0.1, 0.03]}]
        primitive_poses: [{position: {x: 0, y: 0, z: 0.1}}]
      touch_links: [wrist_3_link]
allowed_collision_matrix:
  entry_names: [base_link, wall]
  entry_values:
    - enabled: [false, true]
    - enabled: [true, false]
)";
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  ImportOptions options;
  options.points = 64;
  db::Database db = db::Database::open(dir.file("held.db"));
  importMoveIt(db, dir.file("held.yaml"), kData + "ur5e_request.yaml", robot, options);
  const Scene scene = loadScene(db, 1);
  ASSERT_EQ(scene.obstacles.size(), 2u);
  EXPECT_EQ(scene.obstacles[1].name, "can");
  EXPECT_EQ(scene.obstacles[1].attached_link, "tool0");
  EXPECT_EQ(scene.obstacles[1].allowed_links, std::vector<std::string>{"wrist_3_link"});
  EXPECT_EQ(scene.metadata["held_objects"], 1);
  // The point cloud is the fixed scene only: every point lies on the wall.
  for (const Eigen::Vector3f& p : scene.points) EXPECT_NEAR(p.x(), -1.2, 0.026);

  const ExportedMoveIt files = exportMoveIt(db, 1, robot, dir.file("out"));
  db::Database back = db::Database::open(dir.file("back.db"));
  importMoveIt(back, files.scene_yaml, files.request_yaml, robot, options);
  const Scene again = loadScene(back, 1);
  ASSERT_EQ(again.obstacles.size(), 2u);
  EXPECT_EQ(again.obstacles[0].allowed_links, std::vector<std::string>{"base_link"});
  EXPECT_EQ(again.obstacles[1].attached_link, "tool0");
  EXPECT_EQ(again.obstacles[1].allowed_links, std::vector<std::string>{"wrist_3_link"});
  EXPECT_LT((again.obstacles[1].base_T_shape.matrix() - scene.obstacles[1].base_T_shape.matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);

  std::ofstream(dir.file("bad_link.yaml")) << R"(world:
  collision_objects:
    - id: wall
      primitives: [{type: box, dimensions: [0.05, 2.0, 2.0]}]
robot_state:
  attached_collision_objects:
    - link_name: gripper
      object: {id: can, primitives: [{type: sphere, dimensions: [0.03]}]}
)";
  EXPECT_TRUE(hasSubstr(
      errorMessage([&] {
        importMoveIt(db, dir.file("bad_link.yaml"), kData + "ur5e_request.yaml", robot, options);
      }),
      "object 'can' is held by link 'gripper', which robot 'ur5e' does not have"));
}

TEST(ExportMoveItTest, AnExportedProblemImportsBackToTheSameProblem) {
  TempDir dir;
  db::Database db = db::Database::open(dir.file("a.db"));
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  ImportOptions options;
  options.points = 64;
  importMoveIt(db, kData + "tabletop_scene.yaml", kData + "ur5e_request.yaml", robot, options);
  // A capsule too (no SolidPrimitive for it: it goes out as a mesh).
  const Scene original = loadScene(db, 1);
  const ExportedMoveIt files = exportMoveIt(db, 1, robot, dir.file("out"));
  EXPECT_TRUE(hasSubstr(files.scene_yaml, "out/scene0001.yaml"));
  EXPECT_TRUE(hasSubstr(files.request_yaml, "out/request0001.yaml"));

  db::Database back = db::Database::open(dir.file("b.db"));
  importMoveIt(back, files.scene_yaml, files.request_yaml, robot, options);
  const Scene again = loadScene(back, 1);
  ASSERT_EQ(again.obstacles.size(), original.obstacles.size());
  for (size_t i = 0; i < original.obstacles.size(); ++i) {
    const Obstacle& a = original.obstacles[i];
    const Obstacle& b = again.obstacles[i];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(shapeKind(b.shape), shapeKind(a.shape)) << a.name;
    EXPECT_LT((b.base_T_shape.matrix() - a.base_T_shape.matrix()).cwiseAbs().maxCoeff(), 1e-12)
        << a.name;
    if (const auto* box = std::get_if<Box>(&a.shape))
      EXPECT_EQ(std::get<Box>(b.shape).size_m, box->size_m);
    if (const auto* cyl = std::get_if<Cylinder>(&a.shape)) {
      EXPECT_EQ(std::get<Cylinder>(b.shape).radius_m, cyl->radius_m);
      EXPECT_EQ(std::get<Cylinder>(b.shape).length_m, cyl->length_m);
    }
    if (const auto* mesh = std::get_if<Mesh>(&a.shape)) {
      EXPECT_EQ(std::get<Mesh>(b.shape).mesh->vertices, mesh->mesh->vertices);
      EXPECT_EQ(std::get<Mesh>(b.shape).mesh->faces, mesh->mesh->faces);
    }
  }
  const Problem p = loadProblem(db, 1);
  const Problem q = loadProblem(back, 1);
  EXPECT_EQ(q.start, p.start);  // 17 significant digits: exactly the same doubles
  EXPECT_EQ(q.goal, p.goal);
  EXPECT_LT((q.goal_pose.matrix() - p.goal_pose.matrix()).norm(), 1e-12);
  // The export folder is itself a set.
  const std::vector<MoveItPair> pairs = findMoveItPairs(dir.file("out"), "exported");
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].number, "0001");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { exportMoveIt(db, 7, robot, dir.file("out")); }), "7"));
}

TEST(ImportMeshTest, StlBecomesOneConcaveMeshObstacleWithPoseAndScale) {
  TempDir dir;
  const std::string stl = dir.file("crate.stl");
  saveMesh(tessellate(Box{Eigen::Vector3d(0.2, 0.4, 0.6)}), stl, "stlb");
  db::Database db = db::Database::open(dir.file("import.db"));
  const RobotModel robot = RobotModel::fromUrdfFile(ur5eUrdf());
  Eigen::Isometry3d base_T_mesh = Eigen::Isometry3d::Identity();
  base_T_mesh.translate(Eigen::Vector3d(1.0, 2.0, 3.0));
  base_T_mesh.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  ImportOptions options;
  options.points = 100;
  options.split = "val";
  const int64_t id =
      importMesh(db, stl, base_T_mesh, Eigen::Vector3d(1.0, 2.0, 0.5), &robot, options);

  EXPECT_EQ(count(db, "runs"), 1);
  EXPECT_EQ(count(db, "scenes"), 1);
  EXPECT_EQ(count(db, "robots"), 1);
  EXPECT_EQ(count(db, "problems"), 0);
  const Scene scene = loadScene(db, id);
  ASSERT_EQ(scene.obstacles.size(), 1u);
  EXPECT_EQ(scene.obstacles[0].name, "crate");
  ASSERT_TRUE(std::holds_alternative<Mesh>(scene.obstacles[0].shape));
  const TriangleMesh& mesh = *std::get<Mesh>(scene.obstacles[0].shape).mesh;
  EXPECT_EQ(mesh.faces.size(), 12u);
  // Scaled to 0.2 x 0.8 x 0.3, then turned 90 degrees about z: 0.8 x 0.2 x 0.3 around (1, 2, 3).
  TriangleMesh placed;
  appendTransformed(placed, mesh, scene.obstacles[0].base_T_shape);
  for (const Bounds& b : {bounds(placed), bounds(scene.mesh)}) {
    EXPECT_LT((b.min - Eigen::Vector3d(0.6, 1.9, 2.85)).norm(), 1e-6) << b.min.transpose();
    EXPECT_LT((b.max - Eigen::Vector3d(1.4, 2.1, 3.15)).norm(), 1e-6) << b.max.transpose();
  }
  EXPECT_EQ(scene.points.size(), 100u);
  EXPECT_EQ(scene.metadata["neutral_in_collision"], false);
}

// ------------------------------------------------------------------------------------------
// Export

class ExportSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_.family = "test";
    scene_.obstacles = readMoveItScene(kData + "tabletop_scene.yaml", "base_link").obstacles;
    scene_.mesh = obstaclesMesh(scene_.obstacles);
    scene_.points = sampleSurface(scene_.mesh, 200, 3);
    q_ = Eigen::VectorXd(6);
    q_ << 0.1, -1.2, 1.3, -1.5, -M_PI / 2, 0.25;
    for (const Link& l : robot_.links()) {
      for (const PlacedShape& s : l.collision) robot_faces_ += tessellate(s.shape).faces.size();
    }
  }

  const aiScene* readBack(Assimp::Importer& importer, const std::string& path) {
    const aiScene* s = importer.ReadFile(path, 0);
    EXPECT_NE(s, nullptr) << path << ": " << importer.GetErrorString();
    return s;
  }

  const aiMesh& nodeMesh(const aiScene& s, const std::string& name) {
    const aiNode* node = findNode(s.mRootNode, name);
    EXPECT_NE(node, nullptr) << name;
    if (node == nullptr || node->mNumMeshes != 1) {
      ADD_FAILURE() << "node " << name << " has no single mesh";
      return *s.mMeshes[0];
    }
    return *s.mMeshes[node->mMeshes[0]];
  }

  TempDir dir_;
  Scene scene_;
  RobotModel robot_ = RobotModel::fromUrdfFile(ur5eUrdf());
  Eigen::VectorXd q_;
  size_t robot_faces_ = 0;
};

TEST_F(ExportSceneTest, FormatNames) {
  EXPECT_EQ(exportFormatFromName("gltf"), ExportFormat::Gltf);
  EXPECT_EQ(exportFormatFromName("GLB"), ExportFormat::Glb);
  EXPECT_EQ(exportFormatFromName("obj"), ExportFormat::Obj);
  EXPECT_EQ(exportFormatFromName("ply"), ExportFormat::Ply);
  EXPECT_TRUE(hasSubstr(errorMessage([] { exportFormatFromName("stl"); }),
                        "expected gltf, glb, obj or ply, got 'stl'"));
}

TEST_F(ExportSceneTest, NodeFormatsCarrySceneMeshPointsAndRobot) {
  const size_t faces = scene_.mesh.faces.size();
  const Bounds expected = bounds(scene_.mesh);
  for (ExportFormat format : {ExportFormat::Gltf, ExportFormat::Glb, ExportFormat::Obj}) {
    const std::string path = dir_.file(std::string("scene.") + exportFormatName(format));
    exportScene(scene_, path, format, &robot_, &q_);
    Assimp::Importer importer;
    const aiScene* s = readBack(importer, path);
    ASSERT_NE(s, nullptr);
    SCOPED_TRACE(path);
    const aiMesh& mesh = nodeMesh(*s, "scene");
    EXPECT_EQ(mesh.mNumFaces, faces);
    // Written per triangle corner with the face normal; the glTF exporter then joins corners
    // with the same position and normal.
    EXPECT_EQ(mesh.mNumVertices,
              format == ExportFormat::Obj ? 3 * faces : distinctCorners(scene_.mesh));
    const Bounds b = bounds(mesh);
    EXPECT_LT((b.min - expected.min).norm(), 1e-5);
    EXPECT_LT((b.max - expected.max).norm(), 1e-5);

    const aiMesh& points = nodeMesh(*s, "points");
    EXPECT_EQ(points.mNumVertices, scene_.points.size());
    EXPECT_EQ(points.mPrimitiveTypes, static_cast<unsigned>(aiPrimitiveType_POINT));

    const aiMesh& body = nodeMesh(*s, "robot");
    EXPECT_EQ(body.mNumFaces, robot_faces_);
    KinematicsData data(robot_);
    forwardKinematics(robot_, data, q_);
    const Eigen::Vector3d tool = endEffectorPose(robot_, data).translation();
    const Bounds rb = bounds(body);
    EXPECT_TRUE(
        ((tool.array() > rb.min.array() - 0.05) && (tool.array() < rb.max.array() + 0.05)).all())
        << tool.transpose() << " outside " << rb.min.transpose() << " .. " << rb.max.transpose();
  }
}

TEST_F(ExportSceneTest, GltfRootTurnsBaseZUpToGltfYUp) {
  const std::string path = dir_.file("scene.gltf");
  exportScene(scene_, path, ExportFormat::Gltf);
  Assimp::Importer importer;
  const aiScene* s = readBack(importer, path);
  ASSERT_NE(s, nullptr);
  const aiVector3D up = s->mRootNode->mTransformation * aiVector3D(0, 0, 1);
  EXPECT_NEAR(up.y, 1.0, 1e-6);
  EXPECT_EQ(findNode(s->mRootNode, "robot"), nullptr);
}

TEST_F(ExportSceneTest, PlyIsOneVertexListWithEveryPart) {
  const size_t faces = scene_.mesh.faces.size();
  {
    const std::string path = dir_.file("all.ply");
    exportScene(scene_, path, ExportFormat::Ply, &robot_, &q_);
    Assimp::Importer importer;
    const aiScene* s = readBack(importer, path);
    ASSERT_NE(s, nullptr);
    unsigned vertices = 0, faces_read = 0;
    for (unsigned m = 0; m < s->mNumMeshes; ++m) {
      vertices += s->mMeshes[m]->mNumVertices;
      faces_read += s->mMeshes[m]->mNumFaces;
    }
    EXPECT_EQ(vertices, 3 * faces + scene_.points.size() + 3 * robot_faces_);
    EXPECT_EQ(faces_read, faces + scene_.points.size() + robot_faces_);
  }
  {
    const std::string path = dir_.file("mesh_only.ply");
    exportScene(scene_, path, ExportFormat::Ply, nullptr, nullptr, /*with_points=*/false);
    Assimp::Importer importer;
    const aiScene* s = readBack(importer, path);
    ASSERT_NE(s, nullptr);
    ASSERT_EQ(s->mNumMeshes, 1u);
    EXPECT_EQ(s->mMeshes[0]->mNumVertices, 3 * faces);
    const Bounds b = bounds(*s->mMeshes[0]), expected = bounds(scene_.mesh);
    EXPECT_LT((b.min - expected.min).norm(), 1e-5);
    EXPECT_LT((b.max - expected.max).norm(), 1e-5);
  }
}

TEST_F(ExportSceneTest, EmptySceneAndMissingDirectoryAreErrors) {
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { exportScene(Scene{}, dir_.file("e.obj"), ExportFormat::Obj); }),
                "no obstacles, mesh or points"));
  const std::string bad = dir_.file("missing/x.ply");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { exportScene(scene_, bad, ExportFormat::Ply); }), bad));
}

}  // namespace
}  // namespace fmp::generator
