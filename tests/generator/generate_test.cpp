// Scene assembly, problem sampling and shard jobs: determinism, validity, resume, refusals.
#include "fmp/generator/generate.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/settings_fields.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/db/database.h"
#include "fmp/generator/scene_store.h"

namespace fmp::generator {
namespace {

const std::string kSpec = std::string(FMP_TEST_DATA_DIR) + "/specs/mini_table.json";

using fmp::test::ur5e;

using fmp::test::TempDir;

int64_t count(db::Database& db, const std::string& sql) {
  db::Statement st = db.prepare(sql);
  st.step();
  return st.columnInt64(0);
}

TEST(AssembleScene, DeterministicAndFreeOfInterpenetration) {
  const Spec spec = loadSpec(kSpec);
  SceneSettings settings;
  settings.points = 512;
  const AssembledScene a = assembleScene(spec, 42, settings);
  const AssembledScene b = assembleScene(spec, 42, settings);
  const AssembledScene c = assembleScene(spec, 43, settings);
  ASSERT_EQ(a.scene.obstacles.size(), b.scene.obstacles.size());
  EXPECT_EQ(obstaclesToJson(a.scene.obstacles), obstaclesToJson(b.scene.obstacles));
  EXPECT_EQ(a.scene.points, b.scene.points);
  EXPECT_NE(obstaclesToJson(a.scene.obstacles), obstaclesToJson(c.scene.obstacles));
  EXPECT_EQ(a.scene.points.size(), 512u);
  // 5 table parts + 2..4 blocks.
  EXPECT_GE(a.scene.obstacles.size(), 7u);
  EXPECT_LE(a.scene.obstacles.size(), 9u);
  // Blocks never interpenetrate each other (they rest on the table, 0.5 mm above it).
  for (size_t i = 5; i < a.scene.obstacles.size(); ++i) {
    for (size_t j = i + 1; j < a.scene.obstacles.size(); ++j) {
      EXPECT_GT(obstacleDistance(a.scene.obstacles[i], a.scene.obstacles[j]), 0.0);
    }
    EXPECT_GT(obstacleDistance(a.scene.obstacles[i], a.scene.obstacles[0]), 0.0);  // table top
    EXPECT_LT(obstacleDistance(a.scene.obstacles[i], a.scene.obstacles[0]), 1e-3);
  }
  EXPECT_EQ(a.targets.size(), 1u);  // the table top
}

TEST(AssembleScene, ImpossiblePlacementNamesTheObjectAndCounts) {
  nlohmann::json j = loadSpec(kSpec).json;
  j["objects"][1]["params"]["size_x"] = 2.0;  // a block larger than the table
  const Spec spec = parseSpec(j, "big.json");
  SceneSettings settings;
  settings.placement_tries = 20;
  try {
    assembleScene(spec, 1, settings);
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("big.json: /objects/1: object 'block' could not be placed in 20 tries"),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("too_large_for_surface 20"), std::string::npos) << msg;
  }
}

/// A shard of mini_table with one object too large to place anywhere (every sub-seed fails),
/// written to `dir`; one problem per scene, small clouds.
GenerateSettings neverFitsShard(TempDir& dir) {
  nlohmann::json j = loadSpec(kSpec).json;
  j["objects"][1]["params"]["size_x"] = 2.0;
  GenerateSettings s;
  s.spec_path = dir.file("big.json");
  std::ofstream(s.spec_path) << j.dump(2);
  s.problems_per_scene = 1;
  s.scene.points = 256;
  s.out = dir.file("big.db");
  return s;
}

TEST(GenerateShard, APlacementFailureTriesTheNextSubSeedAndNamesItWhenAllFail) {
  TempDir dir;
  GenerateSettings s = neverFitsShard(dir);
  const std::string& path = s.spec_path;
  s.scenes = 1;
  s.scene_retries = 2;
  s.scene.placement_tries = 10;
  try {
    generateShard(s, ur5e());
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("scene 0: no valid problem in 3 scene samples (rejections: "),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("scene:placement_failed 3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("last placement failure: " + path +
                       ": /objects/1: object 'block' could not be placed in 10 tries"),
              std::string::npos)
        << msg;
  }
}

TEST(GenerateShard, ABarrenSceneIsSkippedAndTheShardGoesOn) {
  // The held-out bins family at seed 1: scene 0 gives no valid problem in its 6 samples (its
  // goals all collide), scene 1 does. Before, scene 0 ended the whole shard.
  TempDir dir;
  GenerateSettings s;
  s.spec_path = std::string(FMP_SOURCE_DIR) + "/scenes/heldout/bins.json";
  s.split = "heldout";
  s.scenes = 2;
  s.problems_per_scene = 5;
  s.seed = 1;
  s.out = dir.file("bins.db");
  const GenerateReport r = generateShard(s, ur5e());
  EXPECT_EQ(r.scenes_barren, 1);
  EXPECT_EQ(r.scenes_written, 1);
  EXPECT_EQ(r.rejections.at("scene:no_problem_found"), 6);
  db::Database db = db::Database::open(s.out);
  db::Statement st = db.prepare("SELECT count(*), min(scene_index) FROM scenes");
  ASSERT_TRUE(st.step());
  EXPECT_EQ(st.columnInt64(0), 1);
  EXPECT_EQ(st.columnInt64(1), 1);
  // The rerun retries the barren scene, skips it again and writes nothing twice.
  const GenerateReport again = generateShard(s, ur5e());
  EXPECT_EQ(again.scenes_barren, 1);
  EXPECT_EQ(again.scenes_skipped, 1);
  EXPECT_EQ(again.scenes_written, 0);
}

TEST(GenerateShard, ASpecWhoseScenesAreMostlyBarrenStopsAfterThree) {
  TempDir dir;
  GenerateSettings s = neverFitsShard(dir);
  s.scenes = 50;
  s.scene_retries = 0;
  s.scene.placement_tries = 5;
  try {
    generateShard(s, ur5e());
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("scene 2: no valid problem in 1 scene samples"), std::string::npos) << msg;
    EXPECT_NE(msg.find("3 of 3 scenes so far had none"), std::string::npos) << msg;
  }
}

TEST(AssembleScene, TriangleBoundIsEnforced) {
  SceneSettings settings;
  settings.max_triangles_per_object = 10;  // a table has more
  try {
    assembleScene(loadSpec(kSpec), 1, settings);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("object 'table' (table) has"), std::string::npos)
        << e.what();
  }
}

TEST(SampleProblems, GoalsReachTheirPosesWithoutCollision) {
  const Spec spec = loadSpec(kSpec);
  SceneSettings settings;
  settings.points = 256;
  const AssembledScene scene = assembleScene(spec, 5, settings);
  CollisionWorld world(ur5e());
  Rejections rejections;
  ProblemSettings ps;
  ps.count = 4;
  const std::vector<Problem> problems =
      sampleProblems(spec, scene, ur5e(), world, 9, ps, rejections);
  ASSERT_EQ(problems.size(), 4u);
  KinematicsData data(ur5e());
  for (const Problem& p : problems) {
    forwardKinematics(ur5e(), data, p.goal);
    EXPECT_LT((endEffectorPose(ur5e(), data).translation() - p.goal_pose.translation()).norm(),
              1e-3);
    EXPECT_NEAR(endEffectorPose(ur5e(), data).linear().col(2).z(), -1.0, 1e-3);  // top-down
    EXPECT_FALSE(world.inCollision(p.goal));
    EXPECT_FALSE(world.inCollision(p.start));
    EXPECT_GE(world.sceneDistance(p.goal, 0.05).distance_m, spec.problems.clearance_m);
    EXPECT_EQ(p.target_region, "above_table");
  }
}

TEST(SampleProblems, TheSphereScreenChangesNothingButSpeed) {
  // The screen is conservative: what it calls free Bullet calls free, and all else goes to
  // Bullet, so the problems must be the same, value for value. A shelf family has near misses.
  for (const std::string& path :
       {kSpec, std::string(FMP_SOURCE_DIR) + "/scenes/specs/shelf_wide.json"}) {
    const Spec spec = loadSpec(path);
    SceneSettings settings;
    settings.points = 64;
    const AssembledScene scene = assembleScene(spec, 3, settings);
    CollisionWorld world(ur5e());
    SphereChecker screen(ur5e());
    ProblemSettings ps;
    ps.count = 6;
    Rejections plain_rejections, screened_rejections;
    const std::vector<Problem> plain =
        sampleProblems(spec, scene, ur5e(), world, 21, ps, plain_rejections);
    const std::vector<Problem> screened =
        sampleProblems(spec, scene, ur5e(), world, 21, ps, screened_rejections, &screen);
    ASSERT_EQ(plain.size(), screened.size()) << path;
    ASSERT_GT(plain.size(), 0u) << path;
    for (size_t i = 0; i < plain.size(); ++i) {
      EXPECT_EQ(plain[i].start, screened[i].start) << path;
      EXPECT_EQ(plain[i].goal, screened[i].goal) << path;
    }
    EXPECT_EQ(plain_rejections, screened_rejections) << path;
  }
}

/// fmp's Panda (robots/panda: URDF, SRDF-derived config with the named state `ready`).
const RobotModel& panda() {
  static const RobotModel robot =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/panda/panda.urdf");
  return robot;
}

Eigen::VectorXd pandaReady() {
  Eigen::VectorXd q(7);
  q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;  // robots/panda/panda.srdf
  return q;
}

TEST(NeutralStart, TheRobotsReadyStateElseTheUr5ePoseElseTheSpecs) {
  Spec spec = loadSpec(std::string(FMP_SOURCE_DIR) + "/scenes/heldout/tabletop.json");
  ASSERT_TRUE(spec.problems.neutral_q.empty());
  // The Panda's config has `ready` (from its SRDF): that is the start, not a UR5e constant.
  EXPECT_EQ(neutralStart(spec, panda()), pandaReady());
  // The UR5e's config has no named state: the pose every UR5e suite and dataset was made with.
  const Eigen::VectorXd ur5e_neutral = neutralStart(spec, ur5e());
  ASSERT_EQ(ur5e_neutral.size(), 6);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(ur5e_neutral[i], kUr5eNeutralQ[static_cast<size_t>(i)]);
  // A spec's own pose wins (moved into the limits), and is refused for a robot of another size.
  spec.problems.neutral_q = {0.1, -1.0, 1.0, -1.0, -1.0, 9.0};
  const Eigen::VectorXd given = neutralStart(spec, ur5e());
  EXPECT_EQ(given[1], -1.0);
  EXPECT_EQ(given[5], ur5e().upperLimits()[5]);
  const std::string message = fmp::test::errorMessage([&] { neutralStart(spec, panda()); });
  EXPECT_TRUE(fmp::test::hasSubstr(message, "tabletop.json: /problems/neutral_q: expected 7"));
  EXPECT_TRUE(fmp::test::hasSubstr(message, "got 6"));
}

TEST(SampleProblems, APandaProblemFromAHeldoutSpecStartsAtReadyAndReachesItsGoal) {
  Spec spec = loadSpec(std::string(FMP_SOURCE_DIR) + "/scenes/heldout/tabletop.json");
  spec.problems.start_neutral = 1.0;  // every start is the neutral one (the spec mixes in 0.3)
  spec.problems.start_target = 0.0;
  SceneSettings settings;
  settings.points = 64;
  const AssembledScene scene = assembleScene(spec, 11, settings);
  CollisionWorld world(panda());
  SphereChecker screen(panda());
  ProblemSettings ps;
  ps.count = 6;
  Rejections rejections;
  const std::vector<Problem> problems =
      sampleProblems(spec, scene, panda(), world, 3, ps, rejections, &screen);
  ASSERT_EQ(problems.size(), 6u);
  EXPECT_EQ(rejections.count("start:neutral:in_collision"), 0u);
  KinematicsData data(panda());
  CollisionWorld judge(panda());
  judge.setObstacles(scene.scene.obstacles);
  for (const Problem& p : problems) {
    EXPECT_EQ(p.start_kind, "neutral");
    EXPECT_EQ(p.start, pandaReady());
    forwardKinematics(panda(), data, p.goal);
    EXPECT_LT((endEffectorPose(panda(), data).translation() - p.goal_pose.translation()).norm(),
              1e-3);
    EXPECT_FALSE(judge.inCollision(p.start));
    EXPECT_FALSE(judge.inCollision(p.goal));
    EXPECT_GE(judge.sceneDistance(p.goal, 0.05).distance_m, spec.problems.clearance_m);
  }
}

TEST(GenerateSettingsFields, EverySettingRoundTripsAndTheJobFieldsAreNotSettings) {
  GenerateSettings s;
  s.problems_per_scene = 7;
  s.seed = 99;
  s.split = "val";
  s.scene.points = 512;
  s.scene.cloud = "camera";
  s.scene.camera.base_T_camera = lookAt({1.5, 0.2, 1.1}, {0.4, 0.0, 0.1});
  s.scene.camera.width = 64;
  s.scene.camera.noise_std_m = 0.002;
  s.scene.placement_tries = 50;
  s.scene.base_clearance_m = 0.25;
  s.scene.max_triangles_per_object = 5000;
  s.problems.tries_per_problem = 20;
  s.problems.check_resolution_rad = 0.02;
  s.scene_retries = 2;
  s.skip_barren_scenes = false;
  s.spec_path = "a.json";  // the job, not a setting
  s.scenes = 12;
  const nlohmann::json j = fmp::settings::toJson(s);
  EXPECT_EQ(j.size(), 13u);  // 12 flat fields and the camera object
  EXPECT_FALSE(j.contains("spec_path") || j.contains("scenes") || j.contains("out"));
  const auto back = fmp::settings::fromJson<GenerateSettings>(j, "run.json");
  EXPECT_EQ(fmp::settings::toJson(back), j);
  EXPECT_EQ(back.scene.camera.base_T_camera.matrix(), s.scene.camera.base_T_camera.matrix());
  EXPECT_EQ(fmp::settings::hash(back), fmp::settings::hash(s));
  // The default camera is the one fmp generate's flags default to.
  EXPECT_EQ(GenerateSettings{}.scene.camera.base_T_camera.matrix(),
            lookAt(kDefaultCameraEye, kDefaultCameraTarget).matrix());
}

TEST(GenerateShard, DeterministicResumableAndRefusesHeldout) {
  TempDir dir;
  GenerateSettings s;
  s.spec_path = kSpec;
  s.scenes = 3;
  s.problems_per_scene = 2;
  s.seed = 11;
  s.scene.points = 256;
  s.out = dir.file("a.db");
  const GenerateReport first = generateShard(s, ur5e());
  EXPECT_EQ(first.scenes_written, 3);
  EXPECT_GE(first.problems_written, 3);  // up to 2 per scene; at least one per scene
  EXPECT_LE(first.problems_written, 6);
  // Rerun: everything is already there.
  const GenerateReport again = generateShard(s, ur5e());
  EXPECT_EQ(again.scenes_written, 0);
  EXPECT_EQ(again.scenes_skipped, 3);
  // An interrupted job (only 1 of 3 scenes) resumed gives the same rows as the full job.
  GenerateSettings partial = s;
  partial.out = dir.file("b.db");
  partial.scenes = 1;
  generateShard(partial, ur5e());
  partial.scenes = 3;
  const GenerateReport resumed = generateShard(partial, ur5e());
  EXPECT_EQ(resumed.scenes_skipped, 1);
  EXPECT_EQ(resumed.scenes_written, 2);
  db::Database a = db::Database::open(s.out), b = db::Database::open(partial.out);
  EXPECT_EQ(count(a, "SELECT count(*) FROM scenes"), 3);
  EXPECT_EQ(count(b, "SELECT count(*) FROM scenes"), 3);
  EXPECT_EQ(count(a, "SELECT count(*) FROM problems"), first.problems_written);
  EXPECT_EQ(count(b, "SELECT count(*) FROM problems"), first.problems_written);
  // Mesh faces are compared as geometry, not bytes: CGAL corefinement may split a coplanar
  // quad along the other diagonal depending on what the process computed before (separate
  // processes running the same command give identical bytes). Same vertices, same face count,
  // same area and volume.
  {
    db::Statement ma = a.prepare("SELECT id FROM scenes ORDER BY scene_index"),
                  mb = b.prepare("SELECT id FROM scenes ORDER BY scene_index");
    while (ma.step()) {
      ASSERT_TRUE(mb.step());
      const Scene sa = loadScene(a, ma.columnInt64(0)), sb = loadScene(b, mb.columnInt64(0));
      EXPECT_EQ(sa.mesh.vertices, sb.mesh.vertices);
      EXPECT_EQ(sa.mesh.faces.size(), sb.mesh.faces.size());
      EXPECT_NEAR(surfaceArea(sa.mesh), surfaceArea(sb.mesh), 1e-9);
      EXPECT_NEAR(enclosedVolume(sa.mesh), enclosedVolume(sb.mesh), 1e-9);
    }
  }
  for (const char* sql : {"SELECT seed, obstacles_json, hex(points), hex(mesh_vertices) FROM "
                          "scenes ORDER BY scene_index",
                          "SELECT hex(start), hex(goal), hex(goal_pose), target_region FROM "
                          "problems ORDER BY scene_id, problem_index"}) {
    db::Statement sa = a.prepare(sql), sb = b.prepare(sql);
    int rows = 0;
    while (sa.step()) {
      ASSERT_TRUE(sb.step());
      for (int c = 0; c < sa.columnCount(); ++c)
        EXPECT_EQ(sa.columnText(c), sb.columnText(c)) << sql << " column " << c;
      ++rows;
    }
    EXPECT_FALSE(sb.step());
    EXPECT_GT(rows, 0);
  }
  // Other settings on the same shard and seed are refused, naming the difference.
  GenerateSettings other = s;
  other.problems_per_scene = 5;
  try {
    generateShard(other, ur5e());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("problems_per_scene = 2"), std::string::npos) << e.what();
  }
  // So is a setting that older runs did not check (the base clearance shapes every scene).
  GenerateSettings wider = s;
  wider.scene.base_clearance_m = 0.3;
  try {
    generateShard(wider, ur5e());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "made with /base_clearance_m = 0.2; this run asks for 0.3 (use another --out"),
              std::string::npos)
        << e.what();
  }
  // The run stores every setting and their hash; a run written before a setting existed (here:
  // without the settings added since) resumes as long as this run keeps their defaults.
  {
    db::Database db = db::Database::open(s.out);
    db::Statement st = db.prepare(
        "SELECT json_extract(settings_json, '$.settings_hash'), "
        "json_extract(settings_json, '$.base_clearance_m'), "
        "json_extract(settings_json, '$.goal_ik') FROM runs WHERE kind = 'generate' "
        "ORDER BY id LIMIT 1");
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.columnText(0), fmp::settings::hash(s));
    EXPECT_EQ(st.columnDouble(1), 0.2);
    // How goal poses became configurations is on record with the run.
    EXPECT_EQ(st.columnText(2),
              "first IK solution from the neutral start; in collision rejects the pose");
    db.exec(
        "UPDATE runs SET settings_json = json_remove(settings_json, '$.settings_hash', "
        "'$.camera', '$.base_clearance_m', '$.max_triangles_per_object', '$.scene_retries', "
        "'$.check_resolution_rad', '$.skip_barren_scenes') WHERE kind = 'generate'");
    // Before schema v9 the run recorded its spec and URDF hashes as bare digits.
    db.exec(
        "UPDATE runs SET settings_json = json_set(settings_json, '$.spec_hash', "
        "substr(json_extract(settings_json, '$.spec_hash'), 9), '$.urdf_hash', "
        "substr(json_extract(settings_json, '$.urdf_hash'), 9)) WHERE kind = 'generate'");
    db::Statement bare = db.prepare(
        "SELECT count(*), sum(length(json_extract(settings_json, '$.spec_hash')) = 16) FROM runs "
        "WHERE kind = 'generate'");
    ASSERT_TRUE(bare.step());
    EXPECT_EQ(bare.columnInt64(1), bare.columnInt64(0));
  }
  const GenerateReport old_run = generateShard(s, ur5e());
  EXPECT_EQ(old_run.scenes_skipped, 3);
  EXPECT_EQ(old_run.scenes_written, 0);
  EXPECT_THROW(generateShard(wider, ur5e()), Error);
  // A held-out spec cannot make training data.
  nlohmann::json held = loadSpec(kSpec).json;
  held["split"] = "heldout";
  const std::string held_path = dir.file("held.json");
  std::ofstream(held_path) << held.dump(2);
  GenerateSettings refused = s;
  refused.spec_path = held_path;
  refused.out = dir.file("c.db");
  try {
    generateShard(refused, ur5e());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "is a held-out family; generating train data from it is refused"),
              std::string::npos)
        << e.what();
  }
}

/// Generates one scene of every shipped spec (training and held-out) for `robot`; returns how
/// many families there were.
int generateEveryShippedFamily(const RobotModel& robot, int problems_per_scene) {
  TempDir dir;
  int families = 0;
  for (const char* folder : {"specs", "heldout"}) {
    for (const auto& entry :
         std::filesystem::directory_iterator(std::string(FMP_SOURCE_DIR) + "/scenes/" + folder)) {
      if (entry.path().extension() != ".json") continue;
      GenerateSettings s;
      s.spec_path = entry.path().string();
      s.scenes = 1;
      s.problems_per_scene = problems_per_scene;
      s.seed = 5;
      s.scene.points = 128;
      s.split = std::string(folder) == "heldout" ? "heldout" : "train";
      s.out = dir.file(entry.path().stem().string() + ".db");
      const GenerateReport r = generateShard(s, robot);
      EXPECT_EQ(r.scenes_written, 1) << s.spec_path;
      EXPECT_GE(r.problems_written, 1) << s.spec_path;
      EXPECT_EQ(r.rejections.count("start:neutral:in_collision"), 0u) << s.spec_path;
      ++families;
    }
  }
  return families;
}

TEST(GenerateShard, EveryShippedFamilyYieldsProblems) {
  EXPECT_GE(generateEveryShippedFamily(ur5e(), 2), 16);
}

TEST(GenerateShard, EveryShippedFamilyYieldsPandaProblems) {
  // The specs are in metres, written for the UR5e; the Panda (7 joints, its SRDF's ready as the
  // neutral start) must find problems in every family too, its neutral start never in collision.
  EXPECT_GE(generateEveryShippedFamily(panda(), 2), 16);
}

}  // namespace
}  // namespace fmp::generator
