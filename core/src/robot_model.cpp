// URDF loading (urdfdom + tinyxml pre-pass), the planning chain and the robot config file.
#include "fmp/core/robot_model.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "fmp/core/error.h"
#include "fmp/core/log.h"
#include "fmp/core/mesh_io.h"

namespace fmp {
namespace fs = std::filesystem;

const char* jointTypeName(JointType type) {
  switch (type) {
    case JointType::Revolute:
      return "revolute";
    case JointType::Continuous:
      return "continuous";
    case JointType::Prismatic:
      return "prismatic";
    case JointType::Fixed:
      return "fixed";
  }
  return "unknown";
}

const char* shapeKind(const Shape& shape) {
  static const char* const kNames[] = {"box", "cylinder", "sphere", "capsule", "mesh"};
  return kNames[shape.index()];
}

namespace {

/// Collects what urdfdom reports through console_bridge so errors can quote it.
class CapturedConsole : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!text_.empty()) text_ += "; ";
      text_ += text;
    }
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

std::mutex& consoleMutex() {
  static std::mutex m;
  return m;
}

std::string readFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read " + what + " file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return t;
}

constexpr size_t kXmlPadding = 64;  ///< zero bytes after the URDF text handed to TinyXML

/// fs::is_regular_file without its filesystem_error: a name the OS refuses (too long, found by
/// fuzz/urdf_fuzz) is simply not a file, and the caller's fmp::Error names it.
bool isRegularFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

/// urdfdom hands attribute values it cannot parse to printf as the format of its message, so a
/// '%' there is undefined behaviour (found by fuzz/urdf_fuzz: "%n" in a box size wrote through
/// a null pointer). No URDF quantity or name needs one.
void refusePercentSigns(const TiXmlElement* element, const std::string& source) {
  for (; element != nullptr; element = element->NextSiblingElement()) {
    for (const TiXmlAttribute* a = element->FirstAttribute(); a != nullptr; a = a->Next()) {
      if (std::string(a->Value()).find('%') != std::string::npos) {
        throw Error(
            source + ":" + std::to_string(element->Row()) + ": <" + element->Value() + " " +
            a->Name() + "=\"" + a->Value() +
            "\">: '%' in a URDF value is not supported (urdfdom would read it as a printf format)");
      }
    }
    if (element->GetText() != nullptr &&
        std::string(element->GetText()).find('%') != std::string::npos) {
      throw Error(
          source + ":" + std::to_string(element->Row()) + ": <" + element->Value() +
          ">: '%' in a URDF value is not supported (urdfdom would read it as a printf format)");
    }
    refusePercentSigns(element->FirstChildElement(), source);
  }
}

/// Structural checks urdfdom does not make (or reports without naming the element): malformed
/// XML with its line, links that are the child of two joints, and cycles.
void prepassXml(const std::string& xml, const std::string& source) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    throw Error(source + ":" + std::to_string(doc.ErrorRow()) +
                ": malformed XML: " + doc.ErrorDesc());
  }
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw Error(source + ": no <robot> element");
  refusePercentSigns(robot, source);
  std::map<std::string, std::string> parent_joint_of;  // child link -> joint
  std::map<std::string, std::string> parent_of;        // child link -> parent link
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const TiXmlElement* parent = j->FirstChildElement("parent");
    const TiXmlElement* child = j->FirstChildElement("child");
    const std::string joint_name = name != nullptr ? name : "?";
    if (parent == nullptr || child == nullptr || parent->Attribute("link") == nullptr ||
        child->Attribute("link") == nullptr) {
      throw Error(source + ":" + std::to_string(j->Row()) + ": joint '" + joint_name +
                  "': needs <parent link=...> and <child link=...>");
    }
    const std::string child_link = child->Attribute("link");
    const auto [it, inserted] = parent_joint_of.emplace(child_link, joint_name);
    if (!inserted) {
      throw Error(source + ": closed loop: link '" + child_link + "' is the child of joints '" +
                  it->second + "' and '" + joint_name +
                  "' (a URDF must be a tree; model loops by cutting one joint)");
    }
    parent_of[child_link] = parent->Attribute("link");
  }
  for (const auto& [start, unused] : parent_of) {
    std::set<std::string> seen{start};
    for (auto it = parent_of.find(start); it != parent_of.end(); it = parent_of.find(it->second)) {
      if (!seen.insert(it->second).second) {
        throw Error(source + ": closed loop through link '" + it->second + "' (joint '" +
                    parent_joint_of[start] + "' leads back to itself)");
      }
    }
  }
}

std::string resolveUri(const std::string& uri, const fs::path& urdf_dir,
                       const std::vector<std::string>& package_paths) {
  const std::string kPackage = "package://";
  const std::string kFile = "file://";
  if (uri.rfind(kFile, 0) == 0) return uri.substr(kFile.size());
  if (uri.rfind(kPackage, 0) != 0) {
    const fs::path p(uri);
    return p.is_absolute() ? p.string() : (urdf_dir / p).lexically_normal().string();
  }
  const std::string rest = uri.substr(kPackage.size());
  const auto slash = rest.find('/');
  const std::string package = rest.substr(0, slash);
  const std::string inner = slash == std::string::npos ? "" : rest.substr(slash + 1);
  std::vector<fs::path> dirs(package_paths.begin(), package_paths.end());
  dirs.push_back(urdf_dir);
  dirs.push_back(urdf_dir.parent_path());
  for (const fs::path& dir : dirs) {
    if (const fs::path c = dir / package / inner; isRegularFile(c)) {
      return c.lexically_normal().string();
    }
    const fs::path named = dir.lexically_normal().filename().empty()
                               ? dir.lexically_normal().parent_path().filename()
                               : dir.lexically_normal().filename();
    if (const fs::path c = dir / inner; named == package && isRegularFile(c)) {
      return c.lexically_normal().string();
    }
  }
  return "";  // caller reports with the search list
}

std::string searchList(const fs::path& urdf_dir, const std::vector<std::string>& package_paths) {
  std::string s;
  for (const auto& p : package_paths) s += p + ", ";
  s += urdf_dir.string() + ", " + urdf_dir.parent_path().string();
  return s;
}

/// The shape of a URDF <collision>; a mesh is found but not read (`mesh_scale` receives its
/// scale; `Mesh::mesh` stays empty until the loader reads the files, in parallel).
PlacedShape convertCollision(const urdf::Collision& collision, const std::string& where,
                             const fs::path& urdf_dir, const RobotLoadOptions& options,
                             Eigen::Vector3d& mesh_scale) {
  if (!collision.geometry) throw Error(where + ": <collision> without <geometry>");
  PlacedShape placed;
  placed.parent_T_shape = toIsometry(collision.origin);
  const urdf::Geometry& g = *collision.geometry;
  switch (g.type) {
    case urdf::Geometry::SPHERE: {
      const auto& s = static_cast<const urdf::Sphere&>(g);
      if (!(s.radius > 0))
        throw Error(where + ": sphere radius must be > 0, got " + std::to_string(s.radius));
      placed.shape = Sphere{s.radius};
      break;
    }
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      if (!(b.dim.x > 0 && b.dim.y > 0 && b.dim.z > 0))
        throw Error(where + ": box size must be > 0");
      placed.shape = Box{Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z)};
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      if (!(c.radius > 0 && c.length > 0))
        throw Error(where + ": cylinder radius and length must be > 0");
      placed.shape = Cylinder{c.radius, c.length};
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(g);
      const std::string path = resolveUri(m.filename, urdf_dir, options.package_paths);
      if (path.empty() || !isRegularFile(path)) {
        throw Error(where + ": mesh '" + m.filename + "' not found (searched: " +
                    (path.empty() ? searchList(urdf_dir, options.package_paths) : path) + ")");
      }
      mesh_scale = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
      placed.shape = Mesh{nullptr, path};
      break;
    }
  }
  return placed;
}

}  // namespace

RobotModel RobotModel::fromUrdfFile(const std::string& path, const RobotLoadOptions& options) {
  if (!isRegularFile(path)) throw Error(path + ": URDF file not found");
  const std::string xml = readFile(path, "URDF");
  RobotLoadOptions opts = options;
  if (opts.config_path.empty()) {
    fs::path config = fs::path(path);
    config.replace_extension(".fmp.json");
    if (isRegularFile(config)) opts.config_path = config.string();
  }
  return fromUrdfString(xml, path, fs::path(path).parent_path().string(), opts);
}

namespace {

/// The URDF parsed by urdfdom after the XML pre-pass; urdfdom's own complaints are quoted.
urdf::ModelInterfaceSharedPtr parseUrdf(const std::string& xml, const std::string& source) {
  // TinyXML 2.6 once read 6 bytes starting 8 bytes past the text's terminating NUL (fuzz/urdf_fuzz,
  // fuzz/known/urdf/): both parsers get the text followed by zeros, so a short overrun of that
  // kind reads zeros inside the buffer. The text they see is unchanged (it ends at the first NUL).
  std::string padded = xml;
  padded.append(kXmlPadding, '\0');
  prepassXml(padded, source);
  std::lock_guard<std::mutex> lock(consoleMutex());
  CapturedConsole console;
  console_bridge::useOutputHandler(&console);
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(padded);
  console_bridge::restorePreviousOutputHandler();
  if (!urdf) {
    throw Error(source + ": not a valid URDF" +
                (console.text().empty() ? std::string() : ": " + console.text()));
  }
  return urdf;
}

/// The robot config JSON (stored text or file), or null when there is none.
nlohmann::json readRobotConfig(const RobotLoadOptions& options, const std::string& where) {
  if (options.config_text.empty() && options.config_path.empty()) return nullptr;
  try {
    return nlohmann::json::parse(options.config_text.empty()
                                     ? readFile(options.config_path, "robot config")
                                     : options.config_text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not valid JSON: " + e.what());
  }
}

/// Links in breadth-first order from the root, so parents come before children.
std::vector<urdf::LinkConstSharedPtr> linksInOrder(const urdf::ModelInterface& urdf,
                                                   const std::string& source) {
  const urdf::LinkConstSharedPtr root = urdf.getRoot();
  if (!root) throw Error(source + ": no root link");
  std::vector<urdf::LinkConstSharedPtr> order{root};
  for (size_t i = 0; i < order.size(); ++i) {
    for (const urdf::JointSharedPtr& uj : order[i]->child_joints)
      order.push_back(urdf.getLink(uj->child_link_name));
  }
  return order;
}

/// The joint above link `child` (parent index from `link_index`), its type, axis and limits
/// checked.
Joint convertJoint(const urdf::Joint& uj, int child, const std::map<std::string, int>& link_index,
                   const std::string& source) {
  Joint joint;
  joint.name = uj.name;
  const std::string where = source + ": joint '" + uj.name + "'";
  switch (uj.type) {
    case urdf::Joint::REVOLUTE:
      joint.type = JointType::Revolute;
      break;
    case urdf::Joint::CONTINUOUS:
      joint.type = JointType::Continuous;
      break;
    case urdf::Joint::PRISMATIC:
      joint.type = JointType::Prismatic;
      break;
    case urdf::Joint::FIXED:
      joint.type = JointType::Fixed;
      break;
    case urdf::Joint::FLOATING:
    case urdf::Joint::PLANAR:
    default:
      throw Error(where + ": type '" +
                  std::string(uj.type == urdf::Joint::FLOATING ? "floating"
                              : uj.type == urdf::Joint::PLANAR ? "planar"
                                                               : "unknown") +
                  "' is not supported (use revolute, continuous, prismatic or fixed)");
  }
  joint.parent_link = link_index.at(uj.parent_link_name);
  joint.child_link = child;
  joint.parent_T_joint = toIsometry(uj.parent_to_joint_origin_transform);
  if (joint.movable()) {
    const Eigen::Vector3d axis(uj.axis.x, uj.axis.y, uj.axis.z);
    if (!(axis.norm() > 1e-12)) throw Error(where + ": <axis> must not be zero");
    joint.axis = axis.normalized();
  }
  if (joint.type == JointType::Revolute || joint.type == JointType::Prismatic) {
    if (!uj.limits)
      throw Error(where + ": a " + jointTypeName(joint.type) + " joint needs <limit>");
    joint.lower = uj.limits->lower;
    joint.upper = uj.limits->upper;
    if (!(joint.lower <= joint.upper)) {
      throw Error(where + ": <limit> lower " + std::to_string(joint.lower) + " > upper " +
                  std::to_string(joint.upper));
    }
  }
  if (uj.limits) joint.max_velocity = uj.limits->velocity;
  return joint;
}

}  // namespace

/// The steps of fromUrdfString, each filling its part of the model.
struct RobotModel::Loader {
  /// Links, their collision shapes (meshes as convex pieces or whole, recorded in link_meshes_)
  /// and the joint above each, from the links in parent-first order.
  static void readLinksAndJoints(RobotModel& model,
                                 const std::vector<urdf::LinkConstSharedPtr>& order,
                                 const std::string& source, const fs::path& urdf_dir,
                                 const RobotLoadOptions& options) {
    std::map<std::string, int> link_index;
    for (size_t i = 0; i < order.size(); ++i) link_index[order[i]->name] = static_cast<int>(i);
    model.links_.resize(order.size());
    std::vector<CollisionToAdd> shapes;
    for (size_t i = 0; i < order.size(); ++i) {
      const urdf::Link& ul = *order[i];
      model.links_[i].name = ul.name;
      std::vector<urdf::CollisionSharedPtr> collisions = ul.collision_array;
      if (collisions.empty() && ul.collision) collisions.push_back(ul.collision);
      for (size_t c = 0; c < collisions.size(); ++c) {
        const std::string where =
            source + ": link '" + ul.name + "' collision " + std::to_string(c);
        CollisionToAdd shape{i, {}, where, Eigen::Vector3d::Ones(), {}};
        shape.placed = convertCollision(*collisions[c], where, urdf_dir, options, shape.mesh_scale);
        shapes.push_back(std::move(shape));
      }
    }
    readMeshes(shapes, options);
    for (CollisionToAdd& c : shapes) addCollision(model, model.links_[c.link], c, options);
    for (size_t i = 0; i < order.size(); ++i) {
      const urdf::Link& ul = *order[i];
      Link& link = model.links_[i];
      if (i == 0) continue;
      link.parent_joint = static_cast<int>(model.joints_.size());
      model.joints_.push_back(
          convertJoint(*ul.parent_joint, static_cast<int>(i), link_index, source));
    }
    // Mimic references (after all joints exist). Joints are in BFS order, so a mimic of a later
    // joint is evaluated with a two-pass fill (see kinematics.cpp).
    for (size_t i = 1; i < order.size(); ++i) {
      const urdf::Joint& uj = *order[i]->parent_joint;
      if (!uj.mimic) continue;
      Joint& joint = model.joints_[static_cast<size_t>(model.links_[i].parent_joint)];
      auto it = std::find_if(model.joints_.begin(), model.joints_.end(),
                             [&](const Joint& j) { return j.name == uj.mimic->joint_name; });
      if (it == model.joints_.end()) {
        throw Error(source + ": joint '" + uj.name + "': <mimic joint='" + uj.mimic->joint_name +
                    "'> names no joint");
      }
      joint.mimic_of = static_cast<int>(it - model.joints_.begin());
      joint.mimic_multiplier = uj.mimic->multiplier;
      joint.mimic_offset = uj.mimic->offset;
    }
  }

  /// A collision shape read from the URDF, and its convex pieces once decomposed.
  struct CollisionToAdd {
    size_t link;
    PlacedShape placed;
    std::string where;
    Eigen::Vector3d mesh_scale;
    std::optional<ConvexDecomposition> pieces;
  };

  /// Reads every mesh file and, in LinkMeshMode::Pieces, decomposes it (a cached file is only
  /// hashed, not parsed), on up to one thread per core: each mesh is independent and the result
  /// does not depend on the thread. Prints what each new decomposition became.
  static void readMeshes(std::vector<CollisionToAdd>& shapes, const RobotLoadOptions& options) {
    std::vector<CollisionToAdd*> meshes;
    for (CollisionToAdd& c : shapes)
      if (std::holds_alternative<Mesh>(c.placed.shape)) meshes.push_back(&c);
    if (meshes.empty()) return;
    const size_t threads =
        std::min<size_t>(meshes.size(), std::max(1u, std::thread::hardware_concurrency()));
    std::atomic<size_t> next{0};
    std::mutex report;
    std::vector<std::exception_ptr> failures(meshes.size());
    auto work = [&] {
      for (size_t k = next++; k < meshes.size(); k = next++) {
        CollisionToAdd& c = *meshes[k];
        Mesh& mesh = std::get<Mesh>(c.placed.shape);
        try {
          if (options.link_meshes == LinkMeshMode::Pieces) {
            c.pieces = decomposeMeshFile(mesh.source, c.mesh_scale,
                                         c.where + " (" + mesh.source + ")", options.decomposition);
          } else {
            mesh.mesh = std::make_shared<TriangleMesh>(loadMesh(mesh.source, c.mesh_scale));
            continue;
          }
        } catch (...) {
          failures[k] = std::current_exception();
          continue;
        }
        const ConvexDecomposition& d = *c.pieces;
        if (d.from_cache) continue;
        std::lock_guard<std::mutex> lock(report);
        spdlog::info("{}: {} triangles -> {} convex piece{} in {:.2f} s ({})", c.where, d.triangles,
                     d.pieces.size(), d.pieces.size() == 1 ? "" : "s", d.seconds,
                     d.decomposed ? fmt::format("gap {:.1f} mm, HACD on {} triangles",
                                                d.gap_m * 1e3, d.decomposed_triangles)
                                  : "its hull");
      }
    };
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : failures)
      if (e) std::rethrow_exception(e);
  }

  /// One collision shape of `link`; a mesh becomes its convex pieces when it was decomposed.
  static void addCollision(RobotModel& model, Link& link, CollisionToAdd& c,
                           const RobotLoadOptions& options) {
    PlacedShape& placed = c.placed;
    const auto* mesh = std::get_if<Mesh>(&placed.shape);
    if (!mesh) {
      link.collision.push_back(std::move(placed));
      return;
    }
    LinkMeshInfo info;
    info.link = link.name;
    info.file = mesh->source;
    if (options.link_meshes == LinkMeshMode::Pieces) {
      const ConvexDecomposition& d = *c.pieces;
      info.decomposed = d.decomposed;
      info.pieces = static_cast<int>(d.pieces.size());
      info.mesh_volume_m3 = d.mesh_volume;
      info.hull_volume_m3 = d.hull_volume;
      info.triangles = d.triangles;
      info.gap_m = d.gap_m;
      for (size_t k = 0; k < d.pieces.size(); ++k) {
        PlacedShape piece;
        piece.parent_T_shape = placed.parent_T_shape;
        piece.shape =
            Mesh{std::make_shared<TriangleMesh>(d.pieces[k]),
                 d.decomposed ? mesh->source + "#piece" + std::to_string(k) : mesh->source};
        link.collision.push_back(std::move(piece));
      }
    } else {
      info.mesh_volume_m3 = meshVolume(*mesh->mesh);
      info.hull_volume_m3 = meshVolume(convexHull(*mesh->mesh));
      info.triangles = static_cast<int>(mesh->mesh->faces.size());
      link.collision.push_back(std::move(placed));
    }
    model.link_meshes_.push_back(std::move(info));
  }

  /// Each link's body (fixed joints folded into their parent) and its movable ancestors.
  static void findBodies(RobotModel& model) {
    model.ancestors_.resize(model.links_.size());
    for (size_t i = 0; i < model.links_.size(); ++i) {
      Link& link = model.links_[i];
      if (link.parent_joint < 0) {
        link.body = static_cast<int>(i);
        continue;
      }
      const Joint& pj = model.joints_[static_cast<size_t>(link.parent_joint)];
      link.body = pj.movable() ? static_cast<int>(i)
                               : model.links_[static_cast<size_t>(pj.parent_link)].body;
      model.ancestors_[i] = model.ancestors_[static_cast<size_t>(pj.parent_link)];
      if (pj.movable()) model.ancestors_[i].push_back(link.parent_joint);
    }
    for (size_t i = 0; i < model.links_.size(); ++i) {
      if (model.links_[i].body == static_cast<int>(i)) model.bodies_.push_back(static_cast<int>(i));
    }
  }

  /// Base and tip (named, or the root and the end of the longest movable chain), the chain's
  /// joints between them and its limits.
  static void choosePlanningChain(RobotModel& model, const std::string& base_name,
                                  const std::string& tip_name, const std::string& source) {
    model.base_link_ = 0;
    if (!base_name.empty()) {
      model.base_link_ = model.findLink(base_name);
      if (model.base_link_ < 0)
        throw Error(source + ": base link '" + base_name + "' is not a link of robot '" +
                    model.name_ + "'");
    }
    auto isBelow = [&](int link, int ancestor) {
      for (int l = link; l >= 0;) {
        if (l == ancestor) return true;
        const int pj = model.links_[static_cast<size_t>(l)].parent_joint;
        l = pj < 0 ? -1 : model.joints_[static_cast<size_t>(pj)].parent_link;
      }
      return false;
    };
    if (!tip_name.empty()) {
      model.tip_link_ = model.findLink(tip_name);
      if (model.tip_link_ < 0)
        throw Error(source + ": tip link '" + tip_name + "' is not a link of robot '" +
                    model.name_ + "'");
    } else {
      size_t best_movable = 0, best_depth = 0;
      model.tip_link_ = model.base_link_;
      for (size_t i = 0; i < model.links_.size(); ++i) {
        if (!isBelow(static_cast<int>(i), model.base_link_)) continue;
        size_t depth = 0;
        for (int l = static_cast<int>(i); model.links_[static_cast<size_t>(l)].parent_joint >= 0;
             l = model
                     .joints_[static_cast<size_t>(
                         model.links_[static_cast<size_t>(l)].parent_joint)]
                     .parent_link) {
          ++depth;
        }
        const size_t movable = model.ancestors_[i].size();
        if (movable > best_movable || (movable == best_movable && depth > best_depth)) {
          best_movable = movable;
          best_depth = depth;
          model.tip_link_ = static_cast<int>(i);
        }
      }
    }
    if (!isBelow(model.tip_link_, model.base_link_)) {
      throw Error(source + ": tip link '" +
                  model.links_[static_cast<size_t>(model.tip_link_)].name +
                  "' is not below base link '" +
                  model.links_[static_cast<size_t>(model.base_link_)].name + "'");
    }
    const std::vector<int>& base_ancestors =
        model.ancestors_[static_cast<size_t>(model.base_link_)];
    for (int j : model.ancestors_[static_cast<size_t>(model.tip_link_)]) {
      if (std::find(base_ancestors.begin(), base_ancestors.end(), j) != base_ancestors.end())
        continue;
      if (model.joints_[static_cast<size_t>(j)].mimic_of >= 0) continue;  // follows its source
      model.joints_[static_cast<size_t>(j)].chain_index = static_cast<int>(model.chain_.size());
      model.chain_.push_back(j);
    }
    if (model.chain_.empty()) {
      throw Error(source + ": no movable joint between base link '" +
                  model.links_[static_cast<size_t>(model.base_link_)].name + "' and tip link '" +
                  model.links_[static_cast<size_t>(model.tip_link_)].name + "'");
    }
    model.lower_.resize(model.dof());
    model.upper_.resize(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      const Joint& j = model.joints_[static_cast<size_t>(model.chain_[static_cast<size_t>(i)])];
      const bool unbounded = j.type == JointType::Continuous;
      model.lower_[i] = unbounded ? -M_PI : j.lower;
      model.upper_[i] = unbounded ? M_PI : j.upper;
    }
  }

  /// The values of the movable joints outside the chain: 0 (clamped into the limits), then the
  /// config's held_joints, then the options'.
  static void holdJoints(RobotModel& model, const nlohmann::json& config,
                         const RobotLoadOptions& options, const std::string& source,
                         const std::string& config_where) {
    std::map<std::string, double> held;
    if (config.contains("held_joints") && config["held_joints"].is_object()) {
      for (const auto& [k, v] : config["held_joints"].items()) {
        if (!v.is_number())
          throw Error(config_where + ": /held_joints/" + k + ": expected a number");
        held[k] = v.get<double>();
      }
    }
    for (const auto& [k, v] : options.held_joint_values) held[k] = v;
    for (Joint& j : model.joints_) {
      if (j.movable() && j.chain_index < 0) j.held_value = std::clamp(0.0, j.lower, j.upper);
    }
    for (const auto& [name, value] : held) {
      const int idx = model.jointIndex(name);
      Joint& j = model.joints_[static_cast<size_t>(idx)];
      if (j.chain_index >= 0) {
        throw Error(source + ": joint '" + name + "' is in the planning chain; it cannot be held");
      }
      if (!j.movable()) throw Error(source + ": joint '" + name + "' is fixed; it cannot be held");
      if (value < j.lower || value > j.upper) {
        throw Error(source + ": held value " + std::to_string(value) + " of joint '" + name +
                    "' is outside its limits [" + std::to_string(j.lower) + ", " +
                    std::to_string(j.upper) + "]");
      }
      j.held_value = value;
    }
  }
};

RobotModel RobotModel::fromUrdfString(const std::string& xml, const std::string& source,
                                      const std::string& base_dir,
                                      const RobotLoadOptions& options) {
  const urdf::ModelInterfaceSharedPtr urdf = parseUrdf(xml, source);
  RobotModel model;
  model.name_ = urdf->getName();
  model.source_ = source;
  model.urdf_text_ = xml;
  model.link_mesh_mode_ = options.link_meshes;
  // Optional robot config: defaults for base/tip and held joints, disabled pairs (read last).
  const std::string config_where =
      options.config_text.empty() ? options.config_path : source + " (stored robot config)";
  const nlohmann::json config = readRobotConfig(options, config_where);
  if (!options.config_text.empty() || !options.config_path.empty())
    model.config_path_ = options.config_path;

  Loader::readLinksAndJoints(model, linksInOrder(*urdf, source), source,
                             base_dir.empty() ? fs::current_path() : fs::path(base_dir), options);
  Loader::findBodies(model);
  const auto configString = [&](const char* key) -> std::string {
    return config.contains(key) && config[key].is_string() ? config[key].get<std::string>() : "";
  };
  Loader::choosePlanningChain(
      model, !options.base_link.empty() ? options.base_link : configString("base_link"),
      !options.tip_link.empty() ? options.tip_link : configString("tip_link"), source);
  Loader::holdJoints(model, config, options, source, config_where);

  model.disabled_matrix_.assign(model.links_.size(), std::vector<char>(model.links_.size(), 0));
  model.addAdjacentPairs();
  if (!options.config_text.empty()) {
    model.loadConfigText(options.config_text, config_where);
  } else if (!options.config_path.empty()) {
    model.loadConfig(options.config_path);
  }
  return model;
}

std::string resolveMeshUri(const std::string& uri, const std::string& urdf_dir,
                           const std::vector<std::string>& package_paths) {
  return resolveUri(uri, fs::path(urdf_dir), package_paths);
}

int RobotModel::findLink(const std::string& name) const {
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int RobotModel::linkIndex(const std::string& name) const {
  const int i = findLink(name);
  if (i < 0) throw Error(source_ + ": no link named '" + name + "'");
  return i;
}

int RobotModel::jointIndex(const std::string& name) const {
  for (size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == name) return static_cast<int>(i);
  }
  throw Error(source_ + ": no joint named '" + name + "'");
}

std::vector<std::string> RobotModel::chainJointNames() const {
  std::vector<std::string> names;
  for (int j : chain_) names.push_back(joints_[static_cast<size_t>(j)].name);
  return names;
}

bool RobotModel::adjacent(int body_a, int body_b) const {
  for (const DisabledPair& p : disabled_pairs_) {
    if (p.reason != "adjacent") continue;
    const int a = findLink(p.link_a), b = findLink(p.link_b);
    if ((a == body_a && b == body_b) || (a == body_b && b == body_a)) return true;
  }
  return false;
}

bool RobotModel::collisionDisabled(int body_a, int body_b) const {
  return disabled_matrix_[static_cast<size_t>(body_a)][static_cast<size_t>(body_b)] != 0;
}

void RobotModel::addAdjacentPairs() {
  auto hasGeometry = [&](int body) {
    for (const Link& l : links_) {
      if (l.body == body && !l.collision.empty()) return true;
    }
    return false;
  };
  for (const Joint& j : joints_) {
    if (!j.movable()) continue;
    const int child = links_[static_cast<size_t>(j.child_link)].body;
    int parent = links_[static_cast<size_t>(j.parent_link)].body;
    // Skip over bodies without geometry, as MoveIt does, so the next solid body up counts.
    std::vector<int> parents{parent};
    while (!hasGeometry(parent) && links_[static_cast<size_t>(parent)].parent_joint >= 0) {
      parent =
          links_[static_cast<size_t>(
                     joints_[static_cast<size_t>(links_[static_cast<size_t>(parent)].parent_joint)]
                         .parent_link)]
              .body;
      parents.push_back(parent);
    }
    for (int p : parents) {
      if (disabled_matrix_[static_cast<size_t>(p)][static_cast<size_t>(child)]) continue;
      disabled_matrix_[static_cast<size_t>(p)][static_cast<size_t>(child)] = 1;
      disabled_matrix_[static_cast<size_t>(child)][static_cast<size_t>(p)] = 1;
      disabled_pairs_.push_back({links_[static_cast<size_t>(p)].name,
                                 links_[static_cast<size_t>(child)].name, "adjacent"});
    }
  }
}

void RobotModel::setDisabledPairs(const std::vector<DisabledPair>& pairs) {
  disabled_pairs_.clear();
  for (auto& row : disabled_matrix_) std::fill(row.begin(), row.end(), 0);
  addAdjacentPairs();
  for (const DisabledPair& p : pairs) {
    const int a = links_[static_cast<size_t>(linkIndex(p.link_a))].body;
    const int b = links_[static_cast<size_t>(linkIndex(p.link_b))].body;
    if (disabled_matrix_[static_cast<size_t>(a)][static_cast<size_t>(b)]) continue;
    disabled_matrix_[static_cast<size_t>(a)][static_cast<size_t>(b)] = 1;
    disabled_matrix_[static_cast<size_t>(b)][static_cast<size_t>(a)] = 1;
    disabled_pairs_.push_back(
        {links_[static_cast<size_t>(a)].name, links_[static_cast<size_t>(b)].name, p.reason});
  }
}

namespace {

/// Reads /collision_spheres: {"bodies": {link: [[x, y, z, r], ...]}, "fit": {...}}.
std::vector<CollisionSphere> parseSpheres(const nlohmann::json& node, const std::string& path,
                                          const RobotModel& model) {
  const std::string where = path + ": /collision_spheres";
  if (!node.is_object() || !node.contains("bodies") || !node["bodies"].is_object()) {
    throw Error(where +
                ": expected {\"bodies\": {link: [[x, y, z, radius], ...]}, \"fit\": {...}}");
  }
  std::vector<CollisionSphere> out;
  for (const auto& [name, list] : node["bodies"].items()) {
    const std::string body_ptr = where + "/bodies/" + name;
    const int link = model.findLink(name);
    if (link < 0)
      throw Error(body_ptr + ": unknown body '" + name + "' (no such link in " + model.source() +
                  ")");
    const int body = model.links()[static_cast<size_t>(link)].body;
    if (body != link) {
      throw Error(body_ptr + ": link is fixed to body '" +
                  model.links()[static_cast<size_t>(body)].name + "'; spheres are stored per body");
    }
    if (!list.is_array()) throw Error(body_ptr + ": expected an array of [x, y, z, radius]");
    for (size_t i = 0; i < list.size(); ++i) {
      const nlohmann::json& e = list[i];
      const std::string ptr = body_ptr + "/" + std::to_string(i);
      if (!e.is_array() || e.size() != 4)
        throw Error(ptr + ": expected [x, y, z, radius], got " + e.dump());
      for (const auto& v : e) {
        if (!v.is_number()) throw Error(ptr + ": expected numbers, got " + e.dump());
      }
      CollisionSphere s;
      s.body = link;
      s.center_body = Eigen::Vector3d(e[0].get<double>(), e[1].get<double>(), e[2].get<double>());
      s.radius_m = e[3].get<double>();
      if (!(s.radius_m > 0) || !std::isfinite(s.radius_m)) {
        throw Error(ptr + "/3: radius must be finite and > 0, got " + e[3].dump());
      }
      if (!s.center_body.allFinite()) throw Error(ptr + ": centre is not finite: " + e.dump());
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace

void RobotModel::setCollisionSpheres(const std::vector<CollisionSphere>& spheres,
                                     const std::string& fit_json) {
  for (size_t i = 0; i < spheres.size(); ++i) {
    const CollisionSphere& s = spheres[i];
    if (s.body < 0 || static_cast<size_t>(s.body) >= links_.size() ||
        links_[static_cast<size_t>(s.body)].body != s.body) {
      throw Error(source_ + ": sphere " + std::to_string(i) + ": link index " +
                  std::to_string(s.body) + " is not a robot body");
    }
    if (!(s.radius_m > 0) || !std::isfinite(s.radius_m) || !s.center_body.allFinite()) {
      throw Error(source_ + ": sphere " + std::to_string(i) + " on body '" +
                  links_[static_cast<size_t>(s.body)].name +
                  "': radius must be finite and > 0, got " + std::to_string(s.radius_m));
    }
  }
  spheres_ = spheres;
  sphere_fit_json_ = fit_json;
}

void RobotModel::loadConfig(const std::string& path) {
  loadConfigText(readFile(path, "robot config"), path);
}

void RobotModel::loadConfigText(const std::string& text, const std::string& path) {
  nlohmann::json config = nlohmann::json::parse(text);
  if (config.contains("collision_spheres")) {
    std::vector<CollisionSphere> spheres = parseSpheres(config["collision_spheres"], path, *this);
    setCollisionSpheres(spheres,
                        config["collision_spheres"].value("fit", nlohmann::json::object()).dump());
  }
  if (config.contains("named_states")) {
    const nlohmann::json& node = config["named_states"];
    if (!node.is_object()) throw Error(path + ": /named_states: expected an object");
    std::map<std::string, Eigen::VectorXd> states;
    for (const auto& [name, values] : node.items()) {
      const std::string ptr = path + ": /named_states/" + name;
      if (!values.is_object()) throw Error(ptr + ": expected {\"joint\": value, ...}");
      Eigen::VectorXd q = Eigen::VectorXd::Constant(dof(), std::nan(""));
      for (const auto& [joint, value] : values.items()) {
        const int j = joints_[static_cast<size_t>(jointIndex(joint))].chain_index;
        if (j < 0) throw Error(ptr + "/" + joint + ": not a joint of the planning chain");
        if (!value.is_number()) throw Error(ptr + "/" + joint + ": expected a number");
        q[j] = value.get<double>();
      }
      states[name] = q;
    }
    setNamedStates(states);
  }
  if (!config.contains("disabled_collision_pairs")) return;
  const nlohmann::json& arr = config["disabled_collision_pairs"];
  if (!arr.is_array()) throw Error(path + ": /disabled_collision_pairs: expected an array");
  std::vector<DisabledPair> pairs;
  for (size_t i = 0; i < arr.size(); ++i) {
    const std::string ptr = path + ": /disabled_collision_pairs/" + std::to_string(i);
    const nlohmann::json& e = arr[i];
    if (!e.is_object() || !e.contains("a") || !e.contains("b") || !e["a"].is_string() ||
        !e["b"].is_string()) {
      throw Error(ptr + ": expected {\"a\": link, \"b\": link, \"reason\": text}");
    }
    for (const char* key : {"a", "b"}) {
      if (findLink(e[key].get<std::string>()) < 0) {
        throw Error(ptr + "/" + key + ": unknown link '" + e[key].get<std::string>() + "'");
      }
    }
    pairs.push_back({e["a"].get<std::string>(), e["b"].get<std::string>(),
                     e.value("reason", std::string("never"))});
  }
  setDisabledPairs(pairs);
}

std::map<std::string, double> RobotModel::heldJointValues() const {
  std::map<std::string, double> held;
  for (const Joint& j : joints_) {
    if (j.movable() && j.chain_index < 0 && j.mimic_of < 0) held[j.name] = j.held_value;
  }
  return held;
}

void RobotModel::saveConfig(const std::string& path, const std::string& provenance_json) const {
  nlohmann::json out;
  out["robot"] = name_;
  out["base_link"] = links_[static_cast<size_t>(base_link_)].name;
  out["tip_link"] = links_[static_cast<size_t>(tip_link_)].name;
  out["held_joints"] = nlohmann::json::object();
  for (const auto& [name, value] : heldJointValues()) out["held_joints"][name] = value;
  nlohmann::json pairs = nlohmann::json::array();
  for (const DisabledPair& p : disabled_pairs_) {
    if (p.reason == "adjacent") continue;  // always re-derived from the tree
    pairs.push_back({{"a", p.link_a}, {"b", p.link_b}, {"reason", p.reason}});
  }
  out["disabled_collision_pairs"] = pairs;
  if (!spheres_.empty()) {
    nlohmann::json bodies = nlohmann::json::object();
    for (const CollisionSphere& sp : spheres_) {
      bodies[links_[static_cast<size_t>(sp.body)].name].push_back(
          {sp.center_body.x(), sp.center_body.y(), sp.center_body.z(), sp.radius_m});
    }
    out["collision_spheres"] = {{"bodies", bodies},
                                {"fit", nlohmann::json::parse(sphere_fit_json_)}};
  }
  if (!named_states_.empty()) {
    nlohmann::json states = nlohmann::json::object();
    const std::vector<std::string> names = chainJointNames();
    for (const auto& [name, q] : named_states_) {
      states[name] = nlohmann::json::object();
      for (int i = 0; i < dof(); ++i) states[name][names[static_cast<size_t>(i)]] = q[i];
    }
    out["named_states"] = states;
  }
  out["provenance"] = nlohmann::json::parse(provenance_json);
  std::ofstream file(path);
  if (!file) throw Error(path + ": cannot write robot config");
  file << out.dump(2) << "\n";
  if (!file) throw Error(path + ": write failed");
}

int RobotModel::jointOutsideLimits(const Eigen::VectorXd& q, double tolerance) const {
  for (int j = 0; j < dof(); ++j) {
    if (!std::isfinite(q[j]) || q[j] < lower_[j] - tolerance || q[j] > upper_[j] + tolerance)
      return j;
  }
  return -1;
}

void RobotModel::checkConfiguration(const Eigen::VectorXd& q, double tolerance) const {
  if (q.size() != dof()) {
    std::string names;
    for (const std::string& n : chainJointNames()) names += (names.empty() ? "" : ", ") + n;
    throw Error(source_ + ": configuration has " + std::to_string(q.size()) +
                " values, the planning chain has " + std::to_string(dof()) + " joints (" + names +
                ")");
  }
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = joints_[static_cast<size_t>(chain_[static_cast<size_t>(i)])];
    if (!std::isfinite(q[i])) {
      throw Error(source_ + ": joint '" + j.name + "' (q[" + std::to_string(i) +
                  "]) is not finite");
    }
    if (j.type == JointType::Continuous) continue;
    if (q[i] < j.lower - tolerance || q[i] > j.upper + tolerance) {
      std::ostringstream msg;
      msg << source_ << ": joint '" << j.name << "' (q[" << i << "]) = " << q[i]
          << " is outside its limits [" << j.lower << ", " << j.upper << "]";
      throw Error(msg.str());
    }
  }
}

void RobotModel::setNamedStates(const std::map<std::string, Eigen::VectorXd>& states) {
  for (const auto& [name, q] : states) {
    try {
      checkConfiguration(q);
    } catch (const Error& e) {
      throw Error("named state '" + name + "': " + e.what());
    }
  }
  named_states_ = states;
}

Eigen::VectorXd RobotModel::neutralConfiguration() const {
  for (const char* name : {"ready", "home"}) {
    if (const auto it = named_states_.find(name); it != named_states_.end()) return it->second;
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(dof());
  for (int i = 0; i < dof(); ++i) q[i] = std::clamp(0.0, lower_[i], upper_[i]);
  return q;
}

}  // namespace fmp
