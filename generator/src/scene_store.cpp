// Reading and writing scenes, problems and robots rows (schema v2).
#include "fmp/generator/scene_store.h"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/db/blob.h"

namespace fmp::generator {

nlohmann::json poseToJson(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  const Eigen::Vector3d& t = pose.translation();
  return {{"xyz", {t.x(), t.y(), t.z()}}, {"quat_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

namespace {

double number(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number())
    throw Error(where + "/" + key + ": expected a number");
  return j[key].get<double>();
}

std::vector<double> numbers(const nlohmann::json& j, const char* key, size_t n,
                            const std::string& where) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != n) {
    throw Error(where + "/" + key + ": expected an array of " + std::to_string(n) + " numbers");
  }
  std::vector<double> out;
  for (const auto& v : j[key]) {
    if (!v.is_number()) throw Error(where + "/" + key + ": expected numbers, got " + v.dump());
    out.push_back(v.get<double>());
  }
  return out;
}

}  // namespace

Eigen::Isometry3d poseFromJson(const nlohmann::json& json, const std::string& where) {
  const std::vector<double> t = numbers(json, "xyz", 3, where);
  const std::vector<double> q = numbers(json, "quat_wxyz", 4, where);
  Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
  if (!(quat.norm() > 1e-9)) throw Error(where + "/quat_wxyz: zero quaternion");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = quat.normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return pose;
}

nlohmann::json obstaclesToJson(const std::vector<Obstacle>& obstacles) {
  nlohmann::json out = nlohmann::json::array();
  for (const Obstacle& o : obstacles) {
    nlohmann::json j{
        {"name", o.name}, {"kind", shapeKind(o.shape)}, {"pose", poseToJson(o.base_T_shape)}};
    if (const auto* b = std::get_if<Box>(&o.shape)) {
      j["size"] = {b->size_m.x(), b->size_m.y(), b->size_m.z()};
    } else if (const auto* c = std::get_if<Cylinder>(&o.shape)) {
      j["radius"] = c->radius_m;
      j["length"] = c->length_m;
    } else if (const auto* s = std::get_if<Sphere>(&o.shape)) {
      j["radius"] = s->radius_m;
    } else if (const auto* c = std::get_if<Capsule>(&o.shape)) {
      j["radius"] = c->radius_m;
      j["length"] = c->length_m;
    } else {
      const Mesh& m = std::get<Mesh>(o.shape);
      nlohmann::json v = nlohmann::json::array(), f = nlohmann::json::array();
      for (const Eigen::Vector3d& p : m.mesh->vertices) v.push_back({p.x(), p.y(), p.z()});
      for (const Eigen::Vector3i& t : m.mesh->faces) f.push_back({t.x(), t.y(), t.z()});
      j["vertices"] = v;
      j["faces"] = f;
      j["source"] = m.source;
    }
    if (!o.allowed_links.empty()) j["allowed_links"] = o.allowed_links;
    if (o.attached()) j["attached_link"] = o.attached_link;
    out.push_back(j);
  }
  return out;
}

std::vector<Obstacle> obstaclesFromJson(const nlohmann::json& json, const std::string& where) {
  if (!json.is_array()) throw Error(where + ": expected an array of obstacles");
  std::vector<Obstacle> out;
  for (size_t i = 0; i < json.size(); ++i) {
    const std::string at = where + "/" + std::to_string(i);
    const nlohmann::json& j = json[i];
    Obstacle o;
    o.name = j.value("name", "obstacle_" + std::to_string(i));
    o.base_T_shape = poseFromJson(j.value("pose", nlohmann::json::object()), at + "/pose");
    const std::string kind = j.value("kind", "");
    if (kind == "box") {
      const std::vector<double> s = numbers(j, "size", 3, at);
      o.shape = Box{Eigen::Vector3d(s[0], s[1], s[2])};
    } else if (kind == "cylinder") {
      o.shape = Cylinder{number(j, "radius", at), number(j, "length", at)};
    } else if (kind == "sphere") {
      o.shape = Sphere{number(j, "radius", at)};
    } else if (kind == "capsule") {
      o.shape = Capsule{number(j, "radius", at), number(j, "length", at)};
    } else if (kind == "mesh") {
      auto mesh = std::make_shared<TriangleMesh>();
      if (!j.contains("vertices") || !j.contains("faces"))
        throw Error(at + ": mesh needs vertices and faces");
      for (const auto& v : j["vertices"])
        mesh->vertices.emplace_back(v.at(0).get<double>(), v.at(1).get<double>(),
                                    v.at(2).get<double>());
      for (const auto& f : j["faces"])
        mesh->faces.emplace_back(f.at(0).get<int>(), f.at(1).get<int>(), f.at(2).get<int>());
      o.shape = Mesh{mesh, j.value("source", std::string())};
    } else {
      throw Error(at + "/kind: expected box, cylinder, sphere, capsule or mesh, got '" + kind +
                  "'");
    }
    if (j.contains("allowed_links")) {
      if (!j["allowed_links"].is_array())
        throw Error(at + "/allowed_links: expected an array of link names");
      for (const auto& l : j["allowed_links"]) {
        if (!l.is_string())
          throw Error(at + "/allowed_links: expected link names, got " + l.dump());
        o.allowed_links.push_back(l.get<std::string>());
      }
    }
    if (j.contains("attached_link")) {
      if (!j["attached_link"].is_string()) throw Error(at + "/attached_link: expected a link name");
      o.attached_link = j["attached_link"].get<std::string>();
    }
    out.push_back(std::move(o));
  }
  return out;
}

int64_t insertScene(db::Database& db, int64_t run_id, std::optional<int64_t> spec_id, int64_t seed,
                    std::optional<int64_t> scene_index, const Scene& scene) {
  db::Statement st = db.prepare(
      "INSERT INTO scenes (run_id, spec_id, family, seed, base_pose, base_pose_shape, "
      "obstacles_json, mesh_vertices, mesh_vertices_shape, mesh_faces, mesh_faces_shape, points, "
      "points_shape, scene_index, metadata_json) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15)");
  st.bind(1, run_id);
  if (spec_id)
    st.bind(2, *spec_id);
  else
    st.bindNull(2);
  st.bind(3, scene.family);
  st.bind(4, seed);
  db::bindArray(st, 5, 6, db::encodePose(scene.world_T_base));
  st.bind(7, obstaclesToJson(scene.obstacles).dump());
  if (!scene.mesh.faces.empty()) {
    std::vector<Eigen::Vector3f> vertices;
    vertices.reserve(scene.mesh.vertices.size());
    for (const Eigen::Vector3d& v : scene.mesh.vertices) vertices.push_back(v.cast<float>());
    db::bindArray(st, 8, 9, db::encodeF32Points(vertices));
    db::bindArray(st, 10, 11, db::encodeI32Faces(scene.mesh.faces));
  } else {
    st.bindNull(8);
    st.bindNull(9);
    st.bindNull(10);
    st.bindNull(11);
  }
  if (!scene.points.empty()) {
    db::bindArray(st, 12, 13, db::encodeF32Points(scene.points));
  } else {
    st.bindNull(12);
    st.bindNull(13);
  }
  if (scene_index)
    st.bind(14, *scene_index);
  else
    st.bindNull(14);
  st.bind(15, scene.metadata.dump());
  st.run();
  return db.lastInsertId();
}

Scene loadScene(db::Database& db, int64_t id) {
  db::Statement st = db.prepare(
      "SELECT family, base_pose, base_pose_shape, obstacles_json, mesh_vertices, "
      "mesh_vertices_shape, mesh_faces, mesh_faces_shape, points, points_shape, metadata_json "
      "FROM scenes WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) throw Error(db.path() + ": no scene with id " + std::to_string(id));
  const std::string where = db.path() + ": scenes/" + std::to_string(id);
  Scene scene;
  scene.family = st.columnText(0);
  scene.world_T_base = db::decodePose(st.columnBlob(1), st.columnText(2), "scenes.base_pose");
  scene.obstacles =
      obstaclesFromJson(nlohmann::json::parse(st.columnText(3)), where + "/obstacles_json");
  if (!st.columnIsNull(4)) {
    for (const Eigen::Vector3f& v :
         db::decodeF32Points(st.columnBlob(4), st.columnText(5), "scenes.mesh_vertices")) {
      scene.mesh.vertices.push_back(v.cast<double>());
    }
    scene.mesh.faces = db::decodeI32Faces(st.columnBlob(6), st.columnText(7), "scenes.mesh_faces");
  }
  if (!st.columnIsNull(8))
    scene.points = db::decodeF32Points(st.columnBlob(8), st.columnText(9), "scenes.points");
  scene.metadata = nlohmann::json::parse(st.columnText(10));
  return scene;
}

int64_t insertProblem(db::Database& db, int64_t run_id, const Problem& p) {
  if (p.start.size() != p.goal.size()) {
    throw Error(db.path() + ": problem start has " + std::to_string(p.start.size()) +
                " values but goal has " + std::to_string(p.goal.size()));
  }
  db::Statement st = db.prepare(
      "INSERT INTO problems (run_id, scene_id, robot_id, family, split, seed, start, start_shape, "
      "goal, goal_shape, goal_pose, goal_pose_shape, target_region, problem_index, start_kind) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15)");
  st.bind(1, run_id);
  st.bind(2, p.scene_id);
  st.bind(3, p.robot_id);
  st.bind(4, p.family);
  st.bind(5, p.split);
  st.bind(6, p.seed);
  db::bindArray(st, 7, 8, db::encodeF64Vector(p.start));
  db::bindArray(st, 9, 10, db::encodeF64Vector(p.goal));
  db::bindArray(st, 11, 12, db::encodePose(p.goal_pose));
  st.bind(13, p.target_region);
  if (p.problem_index)
    st.bind(14, *p.problem_index);
  else
    st.bindNull(14);
  st.bind(15, p.start_kind);
  st.run();
  return db.lastInsertId();
}

Problem loadProblem(db::Database& db, int64_t id) {
  db::Statement st = db.prepare(
      "SELECT scene_id, robot_id, family, split, seed, start, start_shape, goal, goal_shape, "
      "goal_pose, goal_pose_shape, target_region, problem_index, start_kind FROM problems WHERE id "
      "= ?1");
  st.bind(1, id);
  if (!st.step()) throw Error(db.path() + ": no problem with id " + std::to_string(id));
  Problem p;
  p.scene_id = st.columnInt64(0);
  p.robot_id = st.columnInt64(1);
  p.family = st.columnText(2);
  p.split = st.columnText(3);
  p.seed = st.columnIsNull(4) ? 0 : st.columnInt64(4);
  p.start = db::decodeF64Vector(st.columnBlob(5), st.columnText(6), "problems.start");
  p.goal = db::decodeF64Vector(st.columnBlob(7), st.columnText(8), "problems.goal");
  p.goal_pose = db::decodePose(st.columnBlob(9), st.columnText(10), "problems.goal_pose");
  p.target_region = st.columnIsNull(11) ? "" : st.columnText(11);
  if (!st.columnIsNull(12)) p.problem_index = st.columnInt64(12);
  p.start_kind = st.columnIsNull(13) ? "" : st.columnText(13);
  return p;
}

namespace {

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

/// Every mesh file the robot read, with its content hash: what a stored robot must find again.
nlohmann::json meshFiles(const RobotModel& robot) {
  nlohmann::json out = nlohmann::json::array();
  std::set<std::string> seen;
  for (const LinkMeshInfo& m : robot.linkMeshes()) {
    if (!seen.insert(m.file).second) continue;
    const std::string bytes = readWholeFile(m.file);
    out.push_back({{"link", m.link},
                   {"path", std::filesystem::absolute(m.file).string()},
                   {"hash", contentHash(bytes)}});
  }
  return out;
}

/// The robot config as a robots row stores it: the config file the robot was loaded with (its
/// spheres included), else the disabled pairs and held joints it has.
std::string configText(const RobotModel& robot, const nlohmann::json& config_json) {
  if (!robot.configPath().empty()) {
    const std::string text = readWholeFile(robot.configPath());
    if (!text.empty()) return text;
  }
  return config_json.dump();
}

}  // namespace

int64_t ensureRobot(db::Database& db, const RobotModel& robot, int64_t run_id) {
  const std::string hash = contentHash(robot.urdfText());
  const std::string base = robot.links()[static_cast<size_t>(robot.baseLink())].name;
  const std::string tip = robot.links()[static_cast<size_t>(robot.tipLink())].name;
  nlohmann::json config;
  config["base_link"] = base;
  config["tip_link"] = tip;
  config["held_joints"] = nlohmann::json::object();
  for (const auto& [name, value] : robot.heldJointValues()) config["held_joints"][name] = value;
  nlohmann::json pairs = nlohmann::json::array();
  for (const DisabledPair& p : robot.disabledPairs())
    pairs.push_back({{"a", p.link_a}, {"b", p.link_b}, {"reason", p.reason}});
  config["disabled_collision_pairs"] = pairs;
  config["lower"] =
      std::vector<double>(robot.lowerLimits().data(), robot.lowerLimits().data() + robot.dof());
  config["upper"] =
      std::vector<double>(robot.upperLimits().data(), robot.upperLimits().data() + robot.dof());
  config["link_meshes"] = linkMeshModeName(robot.linkMeshMode());
  {
    db::Statement find = db.prepare(
        "SELECT id, urdf_text IS NULL FROM robots WHERE urdf_hash = ?1 AND base_link = ?2 AND "
        "tip_link = ?3 LIMIT 1");
    find.bind(1, hash);
    find.bind(2, base);
    find.bind(3, tip);
    if (find.step()) {
      const int64_t id = find.columnInt64(0);
      if (find.columnInt64(1) != 0) {  // a row written before robots carried their URDF: fill it in
        db::Statement fill = db.prepare(
            "UPDATE robots SET urdf_text = ?2, config_text = ?3, meshes_json = ?4 WHERE id = ?1");
        fill.bind(1, id);
        fill.bind(2, robot.urdfText());
        fill.bind(3, configText(robot, config));
        fill.bind(4, meshFiles(robot).dump());
        fill.run();
      }
      return id;
    }
  }
  db::Statement st = db.prepare(
      "INSERT INTO robots (run_id, name, urdf_path, urdf_hash, dof, joint_names_json, base_link, "
      "tip_link, config_json, urdf_text, config_text, meshes_json) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
      "?7, ?8, ?9, ?10, ?11, ?12)");
  st.bind(1, run_id);
  st.bind(2, robot.name());
  st.bind(3, std::filesystem::absolute(robot.source()).string());
  st.bind(4, hash);
  st.bind(5, static_cast<int64_t>(robot.dof()));
  st.bind(6, nlohmann::json(robot.chainJointNames()).dump());
  st.bind(7, base);
  st.bind(8, tip);
  st.bind(9, config.dump());
  st.bind(10, robot.urdfText());
  st.bind(11, configText(robot, config));
  st.bind(12, meshFiles(robot).dump());
  st.run();
  return db.lastInsertId();
}

RobotModel loadStoredRobot(db::Database& db, int64_t robot_id, LinkMeshMode link_meshes) {
  db::Statement st = db.prepare(
      "SELECT name, urdf_path, urdf_hash, base_link, tip_link, config_json, urdf_text, "
      "config_text, meshes_json "
      "FROM robots WHERE id = ?1");
  st.bind(1, robot_id);
  const std::string where = db.path() + ": robots row " + std::to_string(robot_id);
  if (!st.step()) throw Error(where + ": no such robot");
  const std::string urdf_path = st.columnText(1);
  const std::string urdf_hash = st.columnText(2);
  RobotLoadOptions options;
  options.link_meshes = link_meshes;
  options.base_link = st.columnText(3);
  options.tip_link = st.columnText(4);
  if (st.columnIsNull(6)) {
    // Written before robots carried their URDF: the recorded file, if it is still the same.
    if (!std::filesystem::is_regular_file(urdf_path) ||
        contentHash(readWholeFile(urdf_path)) != urdf_hash) {
      throw Error(
          where + " ('" + st.columnText(0) + "') was stored without its URDF (an older fmp), and " +
          urdf_path +
          (std::filesystem::is_regular_file(urdf_path) ? " has changed since" : " is gone") +
          ": give the robot with --urdf");
    }
    return RobotModel::fromUrdfFile(urdf_path, options);
  }
  const std::string urdf_text = st.columnText(6);
  options.config_text = st.columnIsNull(7) ? "" : st.columnText(7);
  const nlohmann::json meshes =
      st.columnIsNull(8) ? nlohmann::json::array() : nlohmann::json::parse(st.columnText(8));
  // Mesh files are found where they were found before, and must be unchanged.
  for (const auto& m : meshes) {
    const std::string path = m.at("path").get<std::string>();
    if (!std::filesystem::is_regular_file(path)) {
      throw Error(where + ": mesh " + path + " of link '" + m.value("link", "") +
                  "' is missing (moved or deleted since the robot was stored); put it back or give "
                  "the robot with --urdf");
    }
    const std::string now = contentHash(readWholeFile(path));
    if (now != m.at("hash").get<std::string>()) {
      throw Error(where + ": mesh " + path + " of link '" + m.value("link", "") +
                  "' has changed since the robot was stored (hash " +
                  m.at("hash").get<std::string>() + ", now " + now + ")");
    }
  }
  return RobotModel::fromUrdfString(
      urdf_text, urdf_path, std::filesystem::path(urdf_path).parent_path().string(), options);
}

std::optional<int64_t> soleRobotId(db::Database& db, std::optional<int64_t> suite_id) {
  db::Statement st = db.prepare(
      suite_id ? "SELECT DISTINCT p.robot_id FROM suite_problems sp JOIN problems p ON p.id = "
                 "sp.problem_id "
                 "WHERE sp.suite_id = ?1 AND p.robot_id IS NOT NULL ORDER BY 1"
               : "SELECT DISTINCT robot_id FROM problems WHERE robot_id IS NOT NULL ORDER BY 1");
  if (suite_id) st.bind(1, *suite_id);
  std::vector<int64_t> ids;
  while (st.step()) ids.push_back(st.columnInt64(0));
  if (ids.empty()) return std::nullopt;
  if (ids.size() > 1) {
    std::string list;
    for (int64_t id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
    throw Error(db.path() + ": problems of several robots (robots rows " + list +
                "): give the one to use with --urdf");
  }
  return ids.front();
}

}  // namespace fmp::generator
