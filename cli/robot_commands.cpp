// `fmp robot info|fk|check|spheres|setup`: inspect a URDF as fmp sees it, onboard a robot.
#include <fmt/format.h>
#include <tinyxml.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "commands.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/core/robot_model.h"
#include "fmp/core/self_collision.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/core/sphere_model.h"
#include "fmp/core/srdf.h"
#include "fmp/core/version.h"
#include "parse.h"

namespace fmp::cli {
namespace {

struct RobotArgs {
  std::string urdf{FMP_DEFAULT_URDF};
  std::vector<std::string> package_paths;
  std::string base_link, tip_link, config;
  std::vector<std::string> held;
};

void addRobotOptions(CLI::App* cmd, RobotArgs& args) {
  addRobotNameOption(
      *cmd, cmd->add_option("--urdf", args.urdf, "Robot URDF file (default: fmp's own UR5e)"),
      args.urdf);
  cmd->add_option("--package-path", args.package_paths,
                  "Directory searched for package:// mesh URIs (repeatable)");
  cmd->add_option("--base-link", args.base_link,
                  "First link of the planning chain (default: URDF root)");
  cmd->add_option("--tip-link", args.tip_link,
                  "End-effector link (default: end of the longest chain)");
  cmd->add_option("--hold", args.held,
                  "Value of a joint outside the chain, NAME=VALUE (repeatable)");
  cmd->add_option(
      "--config", args.config,
      "Robot config JSON with disabled self-collision pairs (default: <urdf>.fmp.json)");
}

RobotModel loadRobot(const RobotArgs& args) {
  RobotLoadOptions options;
  options.package_paths = args.package_paths;
  options.base_link = args.base_link;
  options.tip_link = args.tip_link;
  options.config_path = args.config;
  for (const std::string& h : args.held) {
    const auto eq = h.find('=');
    if (eq == std::string::npos) throw Error("--hold " + h + ": expected NAME=VALUE");
    try {
      options.held_joint_values[h.substr(0, eq)] = std::stod(h.substr(eq + 1));
    } catch (const std::exception&) {
      throw Error("--hold " + h + ": '" + h.substr(eq + 1) + "' is not a number");
    }
  }
  return RobotModel::fromUrdfFile(args.urdf, options);
}

Eigen::VectorXd parseConfiguration(const std::string& text) {
  std::vector<double> values = parseNumbers("--q", text);
  return Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

nlohmann::json poseJson(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond quat(pose.linear());
  const Eigen::Vector3d& t = pose.translation();
  return {{"xyz", {t.x(), t.y(), t.z()}}, {"quat_wxyz", {quat.w(), quat.x(), quat.y(), quat.z()}}};
}

std::string shapeText(const PlacedShape& placed) {
  std::ostringstream s;
  s << std::setprecision(4);
  std::visit(
      [&](const auto& shape) {
        using T = std::decay_t<decltype(shape)>;
        if constexpr (std::is_same_v<T, Box>) {
          s << "box " << shape.size_m.x() << " x " << shape.size_m.y() << " x " << shape.size_m.z()
            << " m";
        } else if constexpr (std::is_same_v<T, Cylinder>) {
          s << "cylinder r=" << shape.radius_m << " l=" << shape.length_m << " m";
        } else if constexpr (std::is_same_v<T, Sphere>) {
          s << "sphere r=" << shape.radius_m << " m";
        } else if constexpr (std::is_same_v<T, Capsule>) {
          s << "capsule r=" << shape.radius_m << " l=" << shape.length_m << " m";
        } else {
          s << "mesh " << shape.source << " (" << shape.mesh->vertices.size() << " vertices, "
            << shape.mesh->faces.size() << " triangles; convex hull)";
        }
      },
      placed.shape);
  const Eigen::Vector3d& t = placed.parent_T_shape.translation();
  s << " at (" << t.x() << ", " << t.y() << ", " << t.z() << ")";
  return s.str();
}

int robotInfo(const RobotArgs& args) {
  const RobotModel robot = loadRobot(args);
  std::cout << "robot " << robot.name() << " (" << robot.source() << ")\n"
            << "  dof " << robot.dof() << ", base "
            << robot.links()[static_cast<size_t>(robot.baseLink())].name << ", tip "
            << robot.links()[static_cast<size_t>(robot.tipLink())].name << "\n"
            << "joints:\n";
  for (const Joint& j : robot.joints()) {
    std::cout << "  " << std::left << std::setw(22) << j.name << std::setw(11)
              << jointTypeName(j.type);
    if (j.chain_index >= 0) {
      std::cout << "q[" << j.chain_index << "]";
    } else if (j.mimic_of >= 0) {
      std::cout << "mimics " << robot.joints()[static_cast<size_t>(j.mimic_of)].name;
    } else if (j.movable()) {
      std::cout << "held at " << j.held_value;
    }
    if (j.type == JointType::Revolute || j.type == JointType::Prismatic) {
      std::cout << "  limits [" << j.lower << ", " << j.upper << "]";
    }
    std::cout << "\n";
  }
  std::cout << "links (collision shapes in the link frame):\n";
  for (const Link& l : robot.links()) {
    std::cout << "  " << l.name;
    if (l.body != robot.findLink(l.name))
      std::cout << " (fixed to " << robot.links()[static_cast<size_t>(l.body)].name << ")";
    std::cout << "\n";
    for (const PlacedShape& s : l.collision) std::cout << "    " << shapeText(s) << "\n";
  }
  if (!robot.linkMeshes().empty()) {
    int pieces = 0;
    std::cout << "link meshes (" << linkMeshModeName(robot.linkMeshMode()) << "):\n";
    for (const LinkMeshInfo& m : robot.linkMeshes()) {
      pieces += m.pieces;
      std::cout << "  " << std::left << std::setw(22) << m.link << m.triangles << " triangles, "
                << m.pieces << (m.pieces == 1 ? " piece" : " pieces")
                << (m.decomposed
                        ? " (decomposed, gap " + fmt::format("{:.1f}", m.gap_m * 1e3) + " mm)"
                        : " (its hull)")
                << "  " << m.file << "\n";
    }
    std::cout << "  " << pieces << " convex pieces in all\n";
  }
  int adjacent = 0;
  for (const DisabledPair& p : robot.disabledPairs()) adjacent += p.reason == "adjacent";
  std::cout << "self-collision: " << adjacent << " adjacent pairs, "
            << robot.disabledPairs().size() - static_cast<size_t>(adjacent) << " more disabled"
            << (robot.configPath().empty()
                    ? " (no robot config file; run `fmp robot check --write-config`)"
                    : " (from " + robot.configPath() + ")")
            << "\n";
  return 0;
}

int robotFk(const RobotArgs& args, const std::string& q_text, bool json) {
  const RobotModel robot = loadRobot(args);
  const Eigen::VectorXd q = parseConfiguration(q_text);
  KinematicsData data(robot);
  forwardKinematics(robot, data, q);
  if (json) {
    nlohmann::json out;
    out["robot"] = robot.name();
    out["base_link"] = robot.links()[static_cast<size_t>(robot.baseLink())].name;
    out["q"] = std::vector<double>(q.data(), q.data() + q.size());
    for (size_t i = 0; i < robot.links().size(); ++i)
      out["links"][robot.links()[i].name] = poseJson(data.base_T_link[i]);
    out["end_effector"] = poseJson(endEffectorPose(robot, data));
    out["end_effector"]["link"] = robot.links()[static_cast<size_t>(robot.tipLink())].name;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << "poses in the frame of " << robot.links()[static_cast<size_t>(robot.baseLink())].name
            << " (x y z in m, quaternion w x y z)\n"
            << std::fixed << std::setprecision(6);
  auto print = [&](const std::string& name, const Eigen::Isometry3d& pose) {
    const Eigen::Quaterniond quat(pose.linear());
    const Eigen::Vector3d& t = pose.translation();
    std::cout << "  " << std::left << std::setw(20) << name << std::right << std::setw(10) << t.x()
              << std::setw(11) << t.y() << std::setw(11) << t.z() << "   " << std::setw(9)
              << quat.w() << std::setw(10) << quat.x() << std::setw(10) << quat.y() << std::setw(10)
              << quat.z() << "\n";
  };
  for (size_t i = 0; i < robot.links().size(); ++i)
    print(robot.links()[i].name, data.base_T_link[i]);
  print("end effector", endEffectorPose(robot, data));
  return 0;
}

int robotCheck(const RobotArgs& args, int samples, uint64_t seed, const std::string& write_config,
               bool write_default) {
  RobotModel robot = loadRobot(args);
  int problems = 0;
  std::cout << "robot " << robot.name() << ": loads, " << robot.dof() << " DOF, "
            << robot.links().size() << " links, " << robot.bodies().size() << " rigid bodies\n";
  for (int i = 0; i < robot.dof(); ++i) {
    const Joint& j =
        robot.joints()[static_cast<size_t>(robot.chainJoints()[static_cast<size_t>(i)])];
    if (j.type != JointType::Continuous && !(j.upper > j.lower)) {
      std::cout << "  problem: joint '" << j.name << "' has an empty range\n";
      ++problems;
    }
  }
  for (int body : robot.bodies()) {
    bool has = false;
    for (const Link& l : robot.links()) has = has || (l.body == body && !l.collision.empty());
    const bool moves = !robot.ancestorJoints(body).empty();
    if (!has && moves)
      std::cout << "  note: body '" << robot.links()[static_cast<size_t>(body)].name
                << "' has no collision geometry\n";
  }
  SelfCollisionSettings settings;
  settings.samples = samples;
  settings.seed = seed;
  const SelfCollisionReport report = computeDisabledPairs(robot, settings);
  std::cout << "self-collision sampling (" << report.samples << " samples, seed " << seed
            << "): " << report.adjacent.size() << " adjacent, " << report.disabled.size()
            << " disabled, " << report.enabled_pairs << " pairs checked\n";
  for (const DisabledPair& p : report.disabled) {
    std::cout << "  disable " << p.link_a << " - " << p.link_b << " (" << p.reason << ")\n";
  }
  // Compare with the stored list, if any.
  if (!robot.configPath().empty()) {
    auto key = [](const DisabledPair& p) { return std::minmax(p.link_a, p.link_b); };
    std::set<std::pair<std::string, std::string>> stored, fresh;
    for (const DisabledPair& p : robot.disabledPairs())
      if (p.reason != "adjacent") stored.insert(key(p));
    for (const DisabledPair& p : report.disabled) fresh.insert(key(p));
    std::cout << "stored config " << robot.configPath() << ": "
              << (stored == fresh ? "matches the sampling pass" : "differs from the sampling pass")
              << "\n";
  }
  robot.setDisabledPairs(report.disabled);
  CollisionWorld world(robot);
  const Eigen::VectorXd neutral = robot.neutralConfiguration();
  if (world.inSelfCollision(neutral)) {
    std::cout << "  problem: the neutral configuration is in self collision\n";
    ++problems;
  } else {
    std::cout << "neutral configuration: free of self collision\n";
  }
  std::string out = write_config;
  if (out.empty() && write_default) {
    std::filesystem::path p(robot.source());
    out = p.replace_extension(".fmp.json").string();
  }
  if (!out.empty()) {
    nlohmann::json prov{{"code_version", codeVersion()}, {"samples", samples}, {"seed", seed}};
    robot.saveConfig(out, prov.dump());
    std::cout << "wrote " << out << "\n";
  }
  std::cout << (problems == 0 ? "ok" : std::to_string(problems) + " problem(s)") << "\n";
  return problems == 0 ? 0 : 1;
}

struct SphereArgs {
  SphereFitSettings fit;
  std::string from_urdf;
  bool allow_uncovered{false};
  std::string write_to;
  bool write_default{false};
  int agreement{10000};
  uint64_t seed{1};
};

void printSphereFit(const std::vector<BodySphereFit>& bodies) {
  std::cout << std::left << std::setw(22) << "  body" << std::right << std::setw(8) << "spheres"
            << std::setw(8) << "shapes" << std::setw(16) << "cover err (m)" << std::setw(15)
            << "tolerance (m)" << std::setw(14) << "excess vol" << std::setw(14) << "max r (m)"
            << "\n";
  int total = 0;
  for (const BodySphereFit& b : bodies) {
    total += b.spheres;
    std::cout << "  " << std::left << std::setw(20) << b.name << std::right << std::setw(8)
              << b.spheres << std::setw(8) << b.shapes << std::setw(16) << std::setprecision(3)
              << b.covering_error_m << std::setw(15) << b.covering_tolerance_m << std::setw(13)
              << std::fixed << std::setprecision(1) << 100 * b.excess_volume << "%" << std::setw(14)
              << std::setprecision(4) << b.max_radius_m << std::defaultfloat << "\n";
  }
  std::cout
      << "  " << total
      << " spheres; covering error is the largest distance by which one of 20000 surface samples "
      << "per body lies outside every sphere (0 = conservative)\n";
}

int robotSpheres(const RobotArgs& args, const SphereArgs& sa) {
  RobotModel robot = loadRobot(args);
  std::vector<CollisionSphere> model;
  nlohmann::json fit;
  bool uncovered = false;
  if (!sa.from_urdf.empty()) {
    const SpherizedUrdf read = readSpherizedUrdf(robot, sa.from_urdf);
    model = read.spheres;
    const std::vector<BodySphereFit> bodies = measureSphereFit(robot, model);
    std::cout << robot.name() << ": sphere model read from " << sa.from_urdf << " ("
              << read.spheres.size() << " spheres on " << read.links << " links"
              << (read.ignored_shapes > 0
                      ? ", " + std::to_string(read.ignored_shapes) + " other shapes skipped"
                      : std::string())
              << ")\n";
    printSphereFit(bodies);
    const BodySphereFit* worst = nullptr;
    for (const BodySphereFit& b : bodies)
      if (!worst || b.covering_error_m > worst->covering_error_m) worst = &b;
    nlohmann::json measured = nlohmann::json::array();
    for (const BodySphereFit& b : bodies) {
      measured.push_back({{"body", b.name},
                          {"spheres", b.spheres},
                          {"covering_error_m", b.covering_error_m},
                          {"excess_volume", b.excess_volume}});
      if (b.spheres == 0) {
        std::cout << "  problem: body '" << b.name << "' has collision geometry and no sphere\n";
        uncovered = true;
      }
    }
    if (worst && worst->covering_error_m > 1e-4) {
      std::cout << "  not conservative for the robot's collision geometry: worst uncovered "
                << "distance " << std::setprecision(3) << worst->covering_error_m * 1e3
                << " mm on body '" << worst->name << "'" << std::defaultfloat << "\n";
      uncovered = true;
    }
    fit = {{"source", "spherized URDF"},
           {"file", std::filesystem::absolute(sa.from_urdf).string()},
           {"hash", read.hash},
           {"bodies", measured}};
  } else {
    const SphereFitReport report = fitSphereModel(robot, sa.fit);
    model = report.spheres;
    std::cout << robot.name() << ": sphere model, at most " << sa.fit.max_per_body
              << " per body, radial excess " << sa.fit.radial_excess << ", mesh sample spacing "
              << sa.fit.mesh_sample_spacing_m << " m\n";
    printSphereFit(report.bodies);
    fit = report.toJson();
  }
  if (sa.agreement > 0) {
    // Self collision against Bullet on random configurations: the model must never call a
    // Bullet collision free.
    SphereChecker spheres(robot, model);
    CollisionWorld bullet(robot);
    Rng rng(sa.seed);
    int bullet_hits = 0, sphere_hits = 0, false_free = 0;
    for (int i = 0; i < sa.agreement; ++i) {
      const Eigen::VectorXd q = robot.randomConfiguration(rng);
      const bool b = bullet.inSelfCollision(q), s = spheres.inSelfCollision(q);
      bullet_hits += b;
      sphere_hits += s;
      false_free += b && !s;
    }
    std::cout << "self collision on " << sa.agreement << " random configurations: Bullet "
              << bullet_hits << ", spheres " << sphere_hits << ", false free " << false_free
              << "\n";
    if (false_free > 0) {
      std::cout << "  problem: the sphere model missed a self collision\n";
      uncovered = true;
    }
  }
  if (uncovered && !sa.allow_uncovered) {
    std::cout << "not stored: the screen would call free what Bullet calls a collision "
              << "(--allow-uncovered stores it anyway; Bullet still judges every stored path)\n";
    return 1;
  }
  std::string out = sa.write_to;
  if (out.empty() && sa.write_default) {
    out = robot.configPath();
    if (out.empty())
      out = std::filesystem::path(robot.source()).replace_extension(".fmp.json").string();
  }
  if (!out.empty()) {
    fit["code_version"] = codeVersion();
    robot.setCollisionSpheres(model, fit.dump());
    nlohmann::json prov{{"code_version", codeVersion()}};
    if (!robot.configPath().empty()) {
      std::ifstream in(robot.configPath());
      const nlohmann::json old = nlohmann::json::parse(in, nullptr, false);
      if (old.is_object() && old.contains("provenance")) prov = old["provenance"];
    }
    robot.saveConfig(out, prov.dump());
    std::cout << "wrote " << out
              << " (collision_spheres beside the disabled pairs; every later load reads it)\n";
  }
  return 0;
}

struct SetupArgs {
  std::string urdf, srdf, group, out, spheres_from_urdf;
  std::vector<std::string> package_paths;
  int samples{20000};
  uint64_t seed{1};
};

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the file");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

/// Writes `text` to `path` unless the file already holds exactly these bytes (a second setup run
/// with the same inputs leaves every file, and its time stamp, alone). True when it wrote.
bool writeIfChanged(const std::filesystem::path& path, const std::string& text) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec) && readText(path.string()) == text) return false;
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path.string() + ": cannot write");
  out << text;
  if (!out) throw Error(path.string() + ": write failed");
  return true;
}

/// The URDF text with every mesh URI replaced by the file the loader finds, relative to
/// `out_dir`, so the copy loads from there without package paths. `meshes` counts them.
std::string urdfWithResolvedMeshes(const std::string& urdf_path, const std::string& text,
                                   const std::vector<std::string>& package_paths,
                                   const std::filesystem::path& out_dir, int& meshes) {
  namespace fs = std::filesystem;
  TiXmlDocument doc;
  doc.Parse(text.c_str());
  if (doc.Error()) throw Error(urdf_path + ": XML error: " + doc.ErrorDesc());
  std::set<std::string> uris;
  std::vector<const TiXmlElement*> stack{doc.RootElement()};
  while (!stack.empty()) {
    const TiXmlElement* e = stack.back();
    stack.pop_back();
    if (!e) continue;
    if (e->ValueStr() == "mesh" && e->Attribute("filename")) uris.insert(e->Attribute("filename"));
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement())
      stack.push_back(c);
  }
  meshes = static_cast<int>(uris.size());
  const std::string urdf_dir = fs::path(urdf_path).parent_path().string();
  std::string out = text;
  for (const std::string& uri : uris) {
    const std::string file = resolveMeshUri(uri, urdf_dir.empty() ? "." : urdf_dir, package_paths);
    if (file.empty()) throw Error(urdf_path + ": mesh '" + uri + "' not found (--package-path)");
    const std::string relative =
        fs::weakly_canonical(file).lexically_relative(fs::weakly_canonical(out_dir)).string();
    if (relative == uri) continue;
    for (const char quote : {'"', '\''}) {
      const std::string from = std::string("filename=") + quote + uri + quote;
      const std::string to = std::string("filename=") + quote + relative + quote;
      for (size_t at = out.find(from); at != std::string::npos; at = out.find(from, at + to.size()))
        out.replace(at, from.size(), to);
    }
  }
  return out;
}

/// The SRDF's group to plan with: --group, else the only group with a chain.
const SrdfGroup& chooseGroup(const Srdf& srdf, const std::string& wanted) {
  std::string chains;
  const SrdfGroup* only = nullptr;
  int count = 0;
  for (const SrdfGroup& g : srdf.groups) {
    if (g.base_link.empty()) continue;
    chains += (chains.empty() ? "" : ", ") + g.name;
    only = &g;
    ++count;
  }
  if (!wanted.empty()) {
    const SrdfGroup* g = srdf.findGroup(wanted);
    if (!g) throw Error(srdf.source + ": --group " + wanted + ": no such group (" + chains + ")");
    if (g->base_link.empty())
      throw Error(srdf.source + ":" + std::to_string(g->line) + ": group '" + wanted +
                  "' has no <chain>; fmp plans a chain (" + chains + ")");
    return *g;
  }
  if (count != 1) {
    throw Error(srdf.source + ": " + std::to_string(count) + " groups with a <chain>" +
                (chains.empty() ? "" : " (" + chains + ")") + "; name one with --group");
  }
  return *only;
}

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

int robotSetup(const SetupArgs& a) {
  namespace fs = std::filesystem;
  RobotLoadOptions options;
  options.package_paths = a.package_paths;
  options.config_text = "{}";  // the inputs alone, never a config left beside the URDF
  const RobotModel plain = RobotModel::fromUrdfFile(a.urdf, options);
  int movable = 0;
  for (const Joint& j : plain.joints()) movable += j.movable();
  std::cout << "urdf: " << a.urdf << ": robot '" << plain.name() << "', " << plain.links().size()
            << " links, " << plain.joints().size() << " joints (" << movable << " movable), "
            << plain.bodies().size() << " rigid bodies\n";

  std::optional<Srdf> srdf;
  const SrdfGroup* group = nullptr;
  if (!a.srdf.empty()) {
    srdf = readSrdfFile(a.srdf, plain);
    group = &chooseGroup(*srdf, a.group);
    std::vector<std::string> groups, states;
    for (const SrdfGroup& g : srdf->groups) groups.push_back(g.name);
    for (const SrdfState& s : srdf->states) states.push_back(s.name + " (" + s.group + ")");
    std::cout << "srdf: " << a.srdf << ": " << srdf->groups.size() << " groups (" << join(groups)
              << "), " << srdf->disabled_pairs.size() << " disabled pairs, " << srdf->states.size()
              << " named states" << (states.empty() ? "" : " (") << join(states)
              << (states.empty() ? "" : ")")
              << "; ignored: " << (srdf->ignored.empty() ? "nothing" : join(srdf->ignored)) << "\n";
    options.base_link = group->base_link;
    options.tip_link = group->tip_link;
  } else if (!a.group.empty()) {
    throw Error("--group " + a.group + ": needs --srdf");
  }
  RobotModel robot = RobotModel::fromUrdfFile(a.urdf, options);
  std::cout << "group: " << (group ? group->name : "(no SRDF)") << ", chain "
            << robot.links()[static_cast<size_t>(robot.baseLink())].name << " -> "
            << robot.links()[static_cast<size_t>(robot.tipLink())].name << ", " << robot.dof()
            << " DOF (" << join(robot.chainJointNames()) << ")\n";

  if (srdf) {
    robot.setNamedStates(srdf->chainStates(robot, group->name));
    std::vector<std::string> names;
    for (const auto& [name, q] : robot.namedStates()) names.push_back(name);
    const bool named = robot.namedStates().count("ready") || robot.namedStates().count("home");
    std::cout << "named states: " << (names.empty() ? "none" : join(names)) << "; neutral start "
              << (!named                               ? "all zeros (no 'ready' or 'home')"
                  : robot.namedStates().count("ready") ? "'ready'"
                                                       : "'home'")
              << "\n";
  }

  nlohmann::json setup{{"urdf", fs::path(a.urdf).filename().string()},
                       {"urdf_hash", contentHash(robot.urdfText())}};
  if (srdf) {
    std::vector<DisabledPair> pairs;
    for (DisabledPair p : srdf->disabled_pairs) {
      std::transform(p.reason.begin(), p.reason.end(), p.reason.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      const int body_a = robot.links()[static_cast<size_t>(robot.linkIndex(p.link_a))].body;
      const int body_b = robot.links()[static_cast<size_t>(robot.linkIndex(p.link_b))].body;
      // The config re-derives fmp's adjacent pairs; one only the SRDF calls adjacent is kept.
      if (p.reason == "adjacent" && !robot.adjacent(body_a, body_b)) p.reason = "never";
      pairs.push_back(p);
    }
    robot.setDisabledPairs(pairs);
    setup["srdf"] = fs::path(a.srdf).filename().string();
    setup["srdf_hash"] = contentHash(readText(a.srdf));
    setup["group"] = group->name;
    setup["disabled_pairs"] = "srdf";
  } else {
    SelfCollisionSettings settings;
    settings.samples = a.samples;
    settings.seed = a.seed;
    robot.setDisabledPairs(computeDisabledPairs(robot, settings).disabled);
    setup["disabled_pairs"] = {{"samples", a.samples}, {"seed", a.seed}};
  }
  int adjacent = 0;
  for (const DisabledPair& p : robot.disabledPairs()) adjacent += p.reason == "adjacent";
  std::string contacts;
  for (const auto& [body_a, body_b] :
       CollisionWorld(robot).selfCollidingPairs(robot.neutralConfiguration(), false)) {
    contacts += (contacts.empty() ? "" : ", ") + robot.links()[static_cast<size_t>(body_a)].name +
                " - " + robot.links()[static_cast<size_t>(body_b)].name;
  }
  std::cout << "disabled pairs: " << robot.disabledPairs().size() - static_cast<size_t>(adjacent)
            << (srdf ? " from the SRDF"
                     : " by sampling (" + std::to_string(a.samples) + " samples, seed " +
                           std::to_string(a.seed) + ")")
            << ", " << adjacent << " adjacent (always skipped); neutral start "
            << (contacts.empty() ? "free of self collision" : "IN SELF COLLISION: " + contacts)
            << "\n";

  int pieces = 0, decomposed = 0;
  for (const LinkMeshInfo& m : robot.linkMeshes()) {
    pieces += m.pieces;
    decomposed += m.decomposed;
  }
  std::cout << "link meshes: " << robot.linkMeshes().size() << " (" << decomposed
            << " concave, decomposed; " << pieces << " convex pieces in all)\n";

  std::vector<CollisionSphere> spheres;
  nlohmann::json fit;
  std::vector<BodySphereFit> bodies;
  if (!a.spheres_from_urdf.empty()) {
    const SpherizedUrdf read = readSpherizedUrdf(robot, a.spheres_from_urdf);
    spheres = read.spheres;
    bodies = measureSphereFit(robot, spheres);
    fit = {{"source", "spherized URDF"},
           {"file", fs::path(a.spheres_from_urdf).filename().string()},
           {"hash", read.hash}};
  } else {
    const SphereFitReport report = fitSphereModel(robot, SphereFitSettings{});
    spheres = report.spheres;
    bodies = report.bodies;
    fit = report.toJson();
  }
  fit["code_version"] = codeVersion();
  robot.setCollisionSpheres(spheres, fit.dump());
  double worst = 0.0;
  for (const BodySphereFit& b : bodies) worst = std::max(worst, b.covering_error_m);
  std::cout << "spheres: " << spheres.size() << " on " << bodies.size() << " bodies ("
            << (a.spheres_from_urdf.empty() ? "fitted" : "read from " + a.spheres_from_urdf)
            << "), worst covering error " << fmt::format("{:.2f}", worst * 1e3) << " mm\n";

  const fs::path out_dir(a.out);
  fs::create_directories(out_dir);
  int meshes = 0;
  const fs::path urdf_out = out_dir / (robot.name() + ".urdf");
  const bool urdf_written = writeIfChanged(
      urdf_out, urdfWithResolvedMeshes(a.urdf, robot.urdfText(), a.package_paths, out_dir, meshes));
  std::cout << (urdf_written ? "wrote " : "unchanged ") << urdf_out.string() << " (" << meshes
            << " mesh files referenced where they are, none copied)\n";
  const fs::path config_out = out_dir / (robot.name() + ".fmp.json");
  const fs::path scratch = out_dir / ("." + robot.name() + ".fmp.json.tmp");
  robot.saveConfig(scratch.string(),
                   nlohmann::json{{"code_version", codeVersion()}, {"setup", setup}}.dump());
  const std::string config_text = readText(scratch.string());
  fs::remove(scratch);
  std::cout << (writeIfChanged(config_out, config_text) ? "wrote " : "unchanged ")
            << config_out.string() << "\n";
  return 0;
}

}  // namespace

void addRobotCommands(CLI::App& app, Action& action) {
  CLI::App* robot =
      app.add_subcommand("robot", "Inspect a robot: joints, links, FK, self-collision");
  robot->require_subcommand(1);

  auto args = std::make_shared<RobotArgs>();
  CLI::App* info = robot->add_subcommand("info", "DOF, joints, limits, links and collision shapes");
  addRobotOptions(info, *args);
  info->callback([&action, args] { action = [args] { return robotInfo(*args); }; });

  auto q = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* fk = robot->add_subcommand("fk", "Pose of every link and the end effector at q");
  addRobotOptions(fk, *args);
  fk->add_option("--q", *q, "Configuration \"q1,...,qn\" (rad / m), planning-chain order")
      ->required();
  fk->add_flag("--json", *json, "Print JSON instead of a table");
  fk->callback(
      [&action, args, q, json] { action = [args, q, json] { return robotFk(*args, *q, *json); }; });

  auto samples = std::make_shared<int>(20000);
  auto seed = std::make_shared<uint64_t>(1);
  auto write = std::make_shared<std::string>();
  auto write_default = std::make_shared<bool>(false);
  CLI::App* check =
      robot->add_subcommand("check", "Load, find never-colliding pairs by sampling, sanity report");
  addRobotOptions(check, *args);
  check->add_option("--samples", *samples, "Random configurations for the self-collision pass")
      ->capture_default_str();
  check->add_option("--seed", *seed, "Seed of the sampling pass")->capture_default_str();
  auto* w = check->add_option("--write-config-to", *write,
                              "Write the robot config (disabled pairs) to this file");
  check
      ->add_flag("--write-config", *write_default,
                 "Write the robot config beside the URDF (<urdf>.fmp.json)")
      ->excludes(w);
  check->callback([&action, args, samples, seed, write, write_default] {
    action = [=] { return robotCheck(*args, *samples, *seed, *write, *write_default); };
  });

  auto sa = std::make_shared<SphereArgs>();
  CLI::App* spheres = robot->add_subcommand("spheres",
                                            "Fit the conservative sphere model of the robot (the "
                                            "fast collision tier), report its fit, store it");
  addRobotOptions(spheres, *args);
  spheres
      ->add_option("--from-urdf", sa->from_urdf,
                   "Read the sphere model from a spherized URDF (one <sphere> collision per "
                   "sphere per link, as VAMP and cuRobo ship) instead of fitting it")
      ->check(CLI::ExistingFile);
  spheres->add_flag("--allow-uncovered", sa->allow_uncovered,
                    "Store a model even if it leaves collision geometry uncovered");
  spheres->add_option("--max-per-body", sa->fit.max_per_body, "Most spheres per body")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  spheres
      ->add_option("--radial-excess", sa->fit.radial_excess,
                   "Cylinders/capsules: largest sphere radius over shape radius, minus 1")
      ->capture_default_str();
  spheres
      ->add_option("--mesh-spacing", sa->fit.mesh_sample_spacing_m,
                   "Mesh links: hull triangles are bisected to at most this edge (m), each held "
                   "whole by a sphere")
      ->capture_default_str();
  spheres
      ->add_option("--agreement", sa->agreement,
                   "Random configurations to compare self collision with Bullet (0 = skip)")
      ->capture_default_str();
  spheres->add_option("--seed", sa->seed, "Seed of the agreement check")->capture_default_str();
  auto* wt = spheres->add_option("--write-to", sa->write_to,
                                 "Write the robot config with the spheres to this file");
  spheres
      ->add_flag("--write", sa->write_default,
                 "Store the spheres in the robot config (<urdf>.fmp.json, or --config)")
      ->excludes(wt);
  spheres->callback([&action, args, sa] { action = [=] { return robotSpheres(*args, *sa); }; });

  auto setup = std::make_shared<SetupArgs>();
  CLI::App* setup_cmd = robot->add_subcommand(
      "setup",
      "Onboard a robot in one command: URDF (+ SRDF) to <out>/<name>.urdf and <name>.fmp.json "
      "(chain, disabled pairs, named states, sphere model)");
  setup_cmd->add_option("--urdf", setup->urdf, "Robot URDF file")->required();
  setup_cmd->add_option("--srdf", setup->srdf,
                        "MoveIt SRDF: planning group (chain), disabled pairs, named states");
  setup_cmd->add_option("--package-path", setup->package_paths,
                        "Directory searched for package:// mesh URIs (repeatable)");
  setup_cmd->add_option("--group", setup->group,
                        "SRDF group to plan with (default: the only group with a chain)");
  setup_cmd->add_option("--out", setup->out, "Output directory, e.g. robots/NAME/")->required();
  setup_cmd
      ->add_option("--spheres-from-urdf", setup->spheres_from_urdf,
                   "Read the sphere model from a spherized URDF instead of fitting it")
      ->check(CLI::ExistingFile);
  setup_cmd
      ->add_option("--samples", setup->samples,
                   "Without an SRDF: random configurations for the disabled-pair sampling")
      ->capture_default_str();
  setup_cmd->add_option("--seed", setup->seed, "Seed of that sampling")->capture_default_str();
  setup_cmd->callback([&action, setup] { action = [=] { return robotSetup(*setup); }; });
}

}  // namespace fmp::cli
