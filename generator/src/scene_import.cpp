// Imports into a database: MoveIt scene/request pairs and sets, and mesh files.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <assimp/Exporter.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/ik.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/log.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/tessellate.h"
#include "fmp/db/provenance.h"
#include "fmp/generator/point_cloud.h"
#include "fmp/generator/scene_io.h"
#include "scene_io_detail.h"

namespace fmp::generator {
using namespace scene_io_detail;

namespace {

// ---------------------------------------------------------------------------------------------
// Importers

void checkOptions(const ImportOptions& options) {
  if (options.split != "train" && options.split != "val" && options.split != "heldout") {
    throw Error("import: split: expected train, val or heldout, got '" + options.split + "'");
  }
  if (options.points < 1) {
    throw Error("import: points: expected at least 1, got " + std::to_string(options.points));
  }
  if (options.family.empty()) throw Error("import: family: expected a name, got ''");
}

std::string fileHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the file");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return contentHash(bytes.str());
}

nlohmann::json optionsJson(const ImportOptions& options) {
  nlohmann::json out{{"family", options.family},
                     {"split", options.split},
                     {"points", options.points},
                     {"seed", options.seed}};
  // Only when given, so the records of imports without it stay as they were.
  if (!options.package_paths.empty()) out["package_paths"] = options.package_paths;
  return out;
}

nlohmann::json robotJson(const RobotModel& robot) {
  return {{"name", robot.name()},
          {"urdf", robot.source()},
          {"urdf_hash", contentHash(robot.urdfText())}};
}

}  // namespace

namespace {

/// A scene (and problem) read from MoveIt files, ready to be written.
struct PreparedMoveIt {
  Scene scene;
  std::optional<Problem> problem;
  std::string collision;  ///< "" when the start and goal are free, else what collides
};

/// "start: link 'wrist_3_link' with object 'table' (1.2 cm deep)": every colliding pair at q.
std::string collidingPairs(CollisionWorld& world, const Eigen::VectorXd& q, const char* which) {
  const RobotModel& robot = world.robot();
  std::string out;
  auto add = [&](const std::string& text) {
    out += (out.empty() ? std::string(which) + ": " : std::string("; ")) + text;
  };
  for (const Proximity& p : world.nearPairs(q, 0.0, false)) {
    if (p.distance_m > 0) continue;
    std::ostringstream s;
    s.precision(2);
    s << std::fixed << "link '" << linkName(robot, p.link) << "' with object '"
      << world.obstacle(p.obstacle).name << "' (" << -p.distance_m * 100 << " cm deep)";
    add(s.str());
  }
  for (const auto& [a, b] : world.selfCollidingPairs(q, false)) {
    add("link '" + linkName(robot, a) + "' with link '" + linkName(robot, b) +
        "' (self collision)");
  }
  return out;
}

/// `scene_hash` / `request_hash`: the files' hashes when the caller has them already ("" = hash
/// here).
PreparedMoveIt prepareMoveIt(const std::string& scene_yaml, const std::string& request_yaml,
                             const RobotModel& robot, const ImportOptions& options,
                             CollisionWorld* world, std::string scene_hash = "",
                             std::string request_hash = "") {
  const std::string base_frame = linkName(robot, robot.baseLink());
  ImportedScene imported = readMoveItScene(scene_yaml, base_frame, options.package_paths);
  size_t held = 0;
  for (const Obstacle& o : imported.obstacles) {
    if (!o.attached()) continue;
    ++held;
    if (robot.findLink(o.attached_link) < 0) {
      throw Error(scene_yaml + ": robot_state/attached_collision_objects: object '" + o.name +
                  "' is held by link '" + o.attached_link + "', which robot '" + robot.name() +
                  "' does not have");
    }
    for (const std::string& link : o.allowed_links) {
      if (robot.findLink(link) < 0) {
        throw Error(scene_yaml + ": robot_state/attached_collision_objects: object '" + o.name +
                    "': touch link '" + link + "' is not a link of robot '" + robot.name() + "'");
      }
    }
  }
  if (imported.obstacles.size() == held) {
    throw Error(scene_yaml + ": world/collision_objects: no collision objects to import");
  }
  const std::vector<std::string> unknown = allowMoveItContacts(imported, robot);
  if (!unknown.empty()) {
    std::string list;
    for (const std::string& u : unknown) list += (list.empty() ? "'" : ", '") + u + "'";
    spdlog::debug("{}: allowed_collision_matrix: {} neither a robot link nor an object; ignored",
                  scene_yaml, list);
  }
  std::optional<ImportedRequest> request;
  if (!request_yaml.empty()) request = readMoveItRequest(request_yaml, robot);

  PreparedMoveIt out;
  Scene& scene = out.scene;
  scene.family = options.family;
  scene.obstacles = imported.obstacles;
  scene.mesh = obstaclesMesh(scene.obstacles);
  scene.points = sampleSurface(scene.mesh, options.points, options.seed);
  nlohmann::json source{{"kind", "moveit"},
                        {"scene_yaml", scene_yaml},
                        {"scene_hash", scene_hash.empty() ? fileHash(scene_yaml) : scene_hash},
                        {"scene_name", imported.name},
                        {"frame", imported.frame}};
  if (!imported.ignored_fields.empty()) source["ignored_fields"] = imported.ignored_fields;
  if (request) {
    source["request_yaml"] = request_yaml;
    source["request_hash"] = request_hash.empty() ? fileHash(request_yaml) : request_hash;
  }
  scene.metadata["source"] = source;
  scene.metadata["objects"] = imported.obstacles.size() - held;
  if (held > 0) scene.metadata["held_objects"] = held;
  size_t allowed = 0;
  for (const Obstacle& o : imported.obstacles) allowed += o.allowed_links.size();
  if (allowed > 0) scene.metadata["allowed_contacts"] = allowed;
  if (!request) return out;

  std::optional<CollisionWorld> own;
  if (!world) world = &own.emplace(robot);
  world->setObstacles(scene.obstacles);
  const bool start_hit = world->inCollision(request->start);
  std::optional<IkChoice> ik;
  if (request->goal_ik) {
    // A pose goal: of its IK solutions, the collision-free one closest to the start.
    ik = rechooseIk(*request->goal_ik, request->start,
                    [&](const Eigen::VectorXd& q) { return !world->inCollision(q); });
    request->goal = ik->result.q;
  }
  const bool goal_hit = world->inCollision(request->goal);
  if (start_hit) out.collision = collidingPairs(*world, request->start, "start");
  if (goal_hit)
    out.collision +=
        (out.collision.empty() ? "" : "; ") + collidingPairs(*world, request->goal, "goal");
  scene.metadata["request"] = {{"start_in_collision", start_hit},
                               {"goal_in_collision", goal_hit},
                               {"link_meshes", linkMeshModeName(robot.linkMeshMode())}};
  if (!out.collision.empty()) scene.metadata["request"]["collision"] = out.collision;
  KinematicsData data(robot);
  forwardKinematics(robot, data, request->goal);
  Problem& problem = out.problem.emplace();
  problem.family = options.family;
  problem.split = options.split;
  problem.seed = static_cast<int64_t>(options.seed);
  problem.start = request->start;
  problem.goal = request->goal;
  problem.goal_pose = request->goal_pose ? *request->goal_pose : endEffectorPose(robot, data);
  scene.metadata["request"]["goal"] = request->goal_pose ? "pose" : "joints";
  if (ik) scene.metadata["request"]["ik"] = ik->toJson();
  problem.target_region = "imported";
  problem.problem_index = 0;
  problem.start_kind = "imported";
  return out;
}

/// Writes a prepared scene (and problem) under `run_id`; returns the scene id.
int64_t writeMoveIt(db::Database& db, int64_t run_id, const RobotModel& robot,
                    const ImportOptions& options, PreparedMoveIt& prepared) {
  const int64_t scene_id = insertScene(db, run_id, std::nullopt, static_cast<int64_t>(options.seed),
                                       std::nullopt, prepared.scene);
  if (prepared.problem) {
    prepared.problem->scene_id = scene_id;
    prepared.problem->robot_id = ensureRobot(db, robot, run_id);
    insertProblem(db, run_id, *prepared.problem);
  }
  return scene_id;
}

nlohmann::json importSettings(const std::string& what, const RobotModel& robot,
                              const ImportOptions& options) {
  return {{"source", "moveit"},
          {"input", what},
          {"robot", robotJson(robot)},
          {"options", optionsJson(options)}};
}

bool startsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

/// "scene0007.yaml" -> "0007"; "" for any other name.
std::string pairNumber(const std::string& file, const std::string& prefix) {
  if (!startsWith(file, prefix) || file.size() <= prefix.size() + 5 ||
      file.substr(file.size() - 5) != ".yaml")
    return "";
  const std::string n = file.substr(prefix.size(), file.size() - prefix.size() - 5);
  return std::all_of(n.begin(), n.end(),
                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })
             ? n
             : "";
}

void collectPairs(const std::filesystem::path& folder, const std::string& family,
                  std::vector<MoveItPair>& out) {
  std::vector<std::string> numbers;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const std::string n = pairNumber(entry.path().filename().string(), "scene");
    if (!n.empty()) numbers.push_back(n);
  }
  std::sort(numbers.begin(), numbers.end());
  for (const std::string& n : numbers) {
    MoveItPair p{family, n, (folder / ("scene" + n + ".yaml")).string(),
                 (folder / ("request" + n + ".yaml")).string()};
    if (!std::filesystem::is_regular_file(p.request_yaml)) {
      throw Error(p.scene_yaml + ": no request" + n +
                  ".yaml beside it (each sceneNNNN.yaml needs its requestNNNN.yaml)");
    }
    out.push_back(std::move(p));
  }
}

}  // namespace

int64_t importMoveIt(db::Database& db, const std::string& scene_yaml,
                     const std::string& request_yaml, const RobotModel& robot,
                     const ImportOptions& options) {
  checkOptions(options);
  PreparedMoveIt prepared = prepareMoveIt(scene_yaml, request_yaml, robot, options, nullptr);
  if (!prepared.collision.empty())
    spdlog::warn("{}: in collision: {}", request_yaml, prepared.collision);
  nlohmann::json settings = importSettings(scene_yaml, robot, options);
  settings["scene_yaml"] = scene_yaml;
  settings["request_yaml"] = request_yaml;
  db::Transaction transaction(db);
  db::RunInfo info;
  info.kind = "import";
  info.seed = static_cast<int64_t>(options.seed);
  info.settings_json = settings.dump();
  info.note = "import moveit " + scene_yaml + (request_yaml.empty() ? "" : " " + request_yaml);
  const int64_t run_id = db::beginRun(db, info);
  const int64_t scene_id = writeMoveIt(db, run_id, robot, options, prepared);
  db::endRun(db, run_id, "done");
  transaction.commit();
  return scene_id;
}

std::vector<MoveItPair> findMoveItPairs(const std::string& dir, const std::string& flat_family) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw Error(dir + ": not a folder");
  std::vector<MoveItPair> out;
  collectPairs(
      dir, flat_family.empty() ? fs::path(dir).lexically_normal().filename().string() : flat_family,
      out);
  if (out.empty()) {
    std::vector<fs::path> families;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory()) families.push_back(entry.path());
    }
    std::sort(families.begin(), families.end());
    for (const fs::path& f : families) collectPairs(f, f.filename().string(), out);
  }
  if (out.empty()) {
    throw Error(
        dir +
        ": no sceneNNNN.yaml / requestNNNN.yaml pairs, neither in it nor in its family folders");
  }
  return out;
}

MoveItSetReport importMoveItSet(db::Database& db, const std::string& dir, const RobotModel& robot,
                                const MoveItSetOptions& options,
                                const std::function<void(int, int)>& progress) {
  checkOptions(options.import);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<MoveItPair> pairs =
      findMoveItPairs(dir, options.family_given ? options.import.family : "");
  MoveItSetReport report;
  report.pairs = static_cast<int>(pairs.size());

  // What earlier calls imported: (family, scene hash, request hash).
  std::set<std::string> done;
  {
    db::Statement st = db.prepare(
        "SELECT family, json_extract(metadata_json, '$.source.scene_hash'), "
        "json_extract(metadata_json, '$.source.request_hash') "
        "FROM scenes WHERE json_extract(metadata_json, '$.source.kind') = 'moveit'");
    while (st.step()) {
      if (st.columnIsNull(1) || st.columnIsNull(2)) continue;
      done.insert(st.columnText(0) + "|" + st.columnText(1) + "|" + st.columnText(2));
    }
  }
  nlohmann::json settings = importSettings(dir, robot, options.import);
  settings["invalid"] = options.invalid == InvalidProblems::Keep ? "keep" : "skip";
  settings["link_meshes"] = linkMeshModeName(robot.linkMeshMode());
  db::RunInfo info;
  info.kind = "import";
  info.seed = static_cast<int64_t>(options.import.seed);
  info.settings_json = settings.dump();
  info.note = "import moveit --dir " + dir;
  report.run_id = db::beginRun(db, info);

  CollisionWorld world(robot);
  for (size_t i = 0; i < pairs.size(); ++i) {
    const MoveItPair& pair = pairs[i];
    ImportOptions o = options.import;
    o.family = pair.family;
    try {
      const std::string scene_hash = fileHash(pair.scene_yaml),
                        request_hash = fileHash(pair.request_yaml);
      if (done.count(pair.family + "|" + scene_hash + "|" + request_hash)) {
        ++report.already;
      } else {
        PreparedMoveIt prepared = prepareMoveIt(pair.scene_yaml, pair.request_yaml, robot, o,
                                                &world, scene_hash, request_hash);
        prepared.scene.metadata["source"]["number"] = pair.number;
        const bool invalid = !prepared.collision.empty();
        if (invalid) {
          ++report.invalid;
          const bool skip = options.invalid == InvalidProblems::Skip;
          report.messages.push_back(pair.request_yaml + ": in collision (" +
                                    (skip ? "skipped" : "kept") + "): " + prepared.collision);
          if (skip) ++report.invalid_skipped;
        }
        if (!invalid || options.invalid == InvalidProblems::Keep) {
          db::Transaction transaction(db);
          writeMoveIt(db, report.run_id, robot, o, prepared);
          transaction.commit();
          ++report.imported;
        }
      }
    } catch (const Error& e) {
      ++report.rejected;
      report.messages.push_back(std::string("rejected: ") + e.what());
    }
    if (progress) progress(static_cast<int>(i + 1), report.pairs);
  }
  db::endRun(db, report.run_id, "done");
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

int64_t importMesh(db::Database& db, const std::string& mesh_path,
                   const Eigen::Isometry3d& base_T_mesh, const Eigen::Vector3d& scale,
                   const RobotModel* robot, const ImportOptions& options) {
  checkOptions(options);
  if (!(scale.array() > 0).all() || !scale.allFinite()) {
    throw Error(mesh_path + ": scale: expected positive factors, got " + std::to_string(scale.x()) +
                ", " + std::to_string(scale.y()) + ", " + std::to_string(scale.z()));
  }
  Obstacle obstacle;
  obstacle.name = std::filesystem::path(mesh_path).stem().string();
  obstacle.shape =
      Mesh{std::make_shared<const TriangleMesh>(loadMesh(mesh_path, scale)), mesh_path};
  obstacle.base_T_shape = base_T_mesh;

  Scene scene;
  scene.family = options.family;
  scene.obstacles = {obstacle};
  scene.mesh = obstaclesMesh(scene.obstacles);
  scene.points = sampleSurface(scene.mesh, options.points, options.seed);
  scene.metadata["source"] = {{"kind", "mesh"},
                              {"mesh", mesh_path},
                              {"mesh_hash", fileHash(mesh_path)},
                              {"base_T_mesh", poseToJson(base_T_mesh)},
                              {"scale", {scale.x(), scale.y(), scale.z()}}};
  if (robot != nullptr) {
    CollisionWorld world(*robot);
    world.setObstacles(scene.obstacles);
    const bool hit = world.inSceneCollision(robot->neutralConfiguration());
    if (hit)
      spdlog::warn("{}: the mesh collides with robot '{}' at its neutral configuration", mesh_path,
                   robot->name());
    scene.metadata["neutral_in_collision"] = hit;
  }

  nlohmann::json settings{{"source", "mesh"},
                          {"mesh", mesh_path},
                          {"base_T_mesh", poseToJson(base_T_mesh)},
                          {"scale", {scale.x(), scale.y(), scale.z()}},
                          {"options", optionsJson(options)}};
  if (robot != nullptr) settings["robot"] = robotJson(*robot);
  db::Transaction transaction(db);
  db::RunInfo info;
  info.kind = "import";
  info.seed = static_cast<int64_t>(options.seed);
  info.settings_json = settings.dump();
  info.note = "import mesh " + mesh_path;
  const int64_t run_id = db::beginRun(db, info);
  if (robot != nullptr) ensureRobot(db, *robot, run_id);
  const int64_t scene_id = insertScene(db, run_id, std::nullopt, static_cast<int64_t>(options.seed),
                                       std::nullopt, scene);
  db::endRun(db, run_id, "done");
  transaction.commit();
  return scene_id;
}

}  // namespace fmp::generator
