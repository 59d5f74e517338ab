// MoveIt planning scenes and motion plan requests as YAML: reading them (with file, line and field
// in every message) and writing a stored problem back out.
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
// YAML reading with field paths for messages

YAML::Node undefined() { return YAML::Node(YAML::NodeType::Undefined); }
YAML::Node valid(const YAML::Node& node) { return node.IsDefined() ? node : undefined(); }

/// A YAML node together with its file and field path, for messages.
struct Field {
  const std::string* file;
  std::string path;
  YAML::Node node;

  // yaml-cpp's missing entries are "zombie" nodes that throw on most calls; absent entries
  // become valid nodes of type Undefined instead.
  Field child(const std::string& key) const {
    return {file, path.empty() ? key : path + "/" + key,
            node.IsMap() ? valid(node[key]) : undefined()};
  }
  Field item(size_t i) const {
    return {file, path + "/" + std::to_string(i), node.IsSequence() ? valid(node[i]) : undefined()};
  }
  bool present() const { return node.IsDefined() && !node.IsNull(); }

  [[noreturn]] void fail(const std::string& message) const {
    std::string where = *file;
    if (node.IsDefined() && node.Mark().line >= 0)
      where += ":" + std::to_string(node.Mark().line + 1);
    throw Error(where + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + message);
  }
};

/// The value as text for messages: scalars as they are, collections in YAML flow style.
std::string describe(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  if (node.IsNull()) return "null";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

YAML::Node loadYaml(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": file not found");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(path + ": cannot read YAML: " + e.what());
  }
}

double number(const Field& f) {
  if (!f.present() || !f.node.IsScalar()) f.fail("expected a number, got " + describe(f.node));
  double value = 0.0;
  if (!YAML::convert<double>::decode(f.node, value) || !std::isfinite(value)) {
    f.fail("expected a finite number, got " + describe(f.node));
  }
  return value;
}

std::string text(const Field& f) {
  if (!f.node.IsScalar()) f.fail("expected text, got " + describe(f.node));
  return f.node.Scalar();
}

/// The node as a sequence (an absent or null one is empty); anything else is an error.
size_t sequenceSize(const Field& f) {
  if (!f.present()) return 0;
  if (!f.node.IsSequence()) f.fail("expected a list, got " + describe(f.node));
  return f.node.size();
}

Eigen::Vector3d point3(const Field& f) {
  if (f.node.IsSequence()) {
    if (f.node.size() != 3) f.fail("expected 3 numbers [x, y, z], got " + describe(f.node));
    return {number(f.item(0)), number(f.item(1)), number(f.item(2))};
  }
  if (!f.node.IsMap()) f.fail("expected {x, y, z}, got " + describe(f.node));
  Eigen::Vector3d p;
  const char* keys[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const Field c = f.child(keys[k]);
    p[k] = c.present() ? number(c) : 0.0;  // ROS messages omit zero fields
  }
  return p;
}

/// geometry_msgs/Quaternion {x, y, z, w} (or [x, y, z, w]) as a rotation; absent is the
/// identity, and so is a zero quaternion (as MoveIt reads it, with a warning).
Eigen::Matrix3d orientation(const Field& f) {
  if (!f.present()) return Eigen::Matrix3d::Identity();
  double q[4] = {0, 0, 0, 0};  // x y z w
  if (f.node.IsSequence()) {
    if (f.node.size() != 4) f.fail("expected 4 numbers [x, y, z, w], got " + describe(f.node));
    for (size_t k = 0; k < 4; ++k) q[k] = number(f.item(k));
  } else if (f.node.IsMap()) {
    const char* keys[4] = {"x", "y", "z", "w"};
    for (size_t k = 0; k < 4; ++k) {
      const Field c = f.child(keys[k]);
      q[k] = c.present() ? number(c) : 0.0;
    }
  } else {
    f.fail("expected {x, y, z, w}, got " + describe(f.node));
  }
  const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  if (quat.norm() < 1e-12) {
    spdlog::warn("{}: {}: zero quaternion, using the identity orientation", *f.file, f.path);
    return Eigen::Matrix3d::Identity();
  }
  return quat.normalized().toRotationMatrix();
}

/// geometry_msgs/Pose: position {x, y, z}, orientation {x, y, z, w}; absent parts are the
/// identity.
Eigen::Isometry3d pose(const Field& f) {
  if (!f.node.IsMap()) f.fail("expected a pose {position, orientation}, got " + describe(f.node));
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const Field position = f.child("position");
  if (position.present()) out.translation() = point3(position);
  out.linear() = orientation(f.child("orientation"));
  return out;
}

/// A shape_msgs/SolidPrimitive.
Shape primitive(const Field& f) {
  if (!f.node.IsMap()) f.fail("expected a primitive {type, dimensions}, got " + describe(f.node));
  const Field type_field = f.child("type");
  if (!type_field.present() || !type_field.node.IsScalar()) {
    type_field.fail("expected box, sphere or cylinder (or 1, 2, 3), got " +
                    describe(type_field.node));
  }
  const std::string type = lower(type_field.node.Scalar());
  std::string kind;
  if (type == "box" || type == "1") {
    kind = "box";
  } else if (type == "sphere" || type == "2") {
    kind = "sphere";
  } else if (type == "cylinder" || type == "3") {
    kind = "cylinder";
  } else if (type == "cone" || type == "4") {
    type_field.fail("cone primitives are not supported (fmp has no cone shape; use a mesh), got " +
                    describe(type_field.node));
  } else {
    type_field.fail("expected box, sphere or cylinder (or 1, 2, 3), got " +
                    describe(type_field.node));
  }
  const Field dims = f.child("dimensions");
  const size_t expected = kind == "box" ? 3 : kind == "sphere" ? 1 : 2;
  const char* layout = kind == "box"      ? "[x, y, z]"
                       : kind == "sphere" ? "[radius]"
                                          : "[height, radius]";
  if (!dims.node.IsSequence() || dims.node.size() != expected) {
    dims.fail("expected " + std::to_string(expected) + (expected == 1 ? " number " : " numbers ") +
              layout + " for a " + kind + ", got " +
              (dims.node.IsSequence() ? std::to_string(dims.node.size()) + ": " : std::string()) +
              describe(dims.node));
  }
  std::vector<double> d;
  for (size_t k = 0; k < expected; ++k) {
    d.push_back(number(dims.item(k)));
    if (!(d.back() > 0))
      dims.fail("expected positive sizes " + std::string(layout) + " in metres, got " +
                describe(dims.node));
  }
  if (kind == "box") return Box{Eigen::Vector3d(d[0], d[1], d[2])};
  if (kind == "sphere") return Sphere{d[0]};
  return Cylinder{d[1], d[0]};  // SolidPrimitive: CYLINDER_HEIGHT = 0, CYLINDER_RADIUS = 1
}

/// A shape_msgs/Mesh.
Shape meshShape(const Field& f, const std::string& source) {
  if (!f.node.IsMap()) f.fail("expected a mesh {vertices, triangles}, got " + describe(f.node));
  auto mesh = std::make_shared<TriangleMesh>();
  const Field vertices = f.child("vertices");
  const size_t nv = sequenceSize(vertices);
  for (size_t v = 0; v < nv; ++v) mesh->vertices.push_back(point3(vertices.item(v)));
  const Field triangles = f.child("triangles");
  const size_t nt = sequenceSize(triangles);
  if (nt == 0) triangles.fail("expected at least one triangle, got " + describe(triangles.node));
  for (size_t t = 0; t < nt; ++t) {
    const Field tri = triangles.item(t);
    const Field idx = tri.node.IsMap() ? tri.child("vertex_indices") : tri;
    if (!idx.node.IsSequence() || idx.node.size() != 3) {
      idx.fail("expected 3 vertex indices, got " + describe(idx.node));
    }
    Eigen::Vector3i face;
    for (size_t k = 0; k < 3; ++k) {
      const double i = number(idx.item(k));
      if (i != std::floor(i) || i < 0 || i >= static_cast<double>(nv)) {
        idx.item(k).fail("expected a vertex index in [0, " + std::to_string(nv) + "), got " +
                         describe(idx.item(k).node));
      }
      face[static_cast<int>(k)] = static_cast<int>(i);
    }
    mesh->faces.push_back(face);
  }
  return Mesh{mesh, source};
}

bool acceptedFrame(const std::string& frame, const std::string& base_frame) {
  return frame.empty() || frame == "world" || frame == "/world" ||
         (!base_frame.empty() && (frame == base_frame || frame == "/" + base_frame));
}

// ---------------------------------------------------------------------------------------------
// MotionPlanRequest

/// Values of every chain joint named in a list, by name; checks names against the robot.
class JointCollector {
 public:
  JointCollector(const RobotModel& robot, const std::string& file, std::string what)
      : robot_(robot), file_(file), what_(std::move(what)), names_(robot.chainJointNames()) {
    for (const Joint& j : robot.joints()) known_.insert(j.name);
  }

  void add(const Field& name_field, double value) {
    const std::string name = text(name_field);
    if (known_.count(name) == 0) {
      name_field.fail("unknown joint '" + name + "' (robot '" + robot_.name() +
                      "' has no such joint)");
    }
    const auto it = std::find(names_.begin(), names_.end(), name);
    if (it == names_.end()) return;  // a URDF joint outside the planning chain
    if (!values_.emplace(name, value).second) name_field.fail("joint '" + name + "' given twice");
  }

  Eigen::VectorXd finish(const Field& list) const {
    Eigen::VectorXd q(robot_.dof());
    for (size_t i = 0; i < names_.size(); ++i) {
      const auto it = values_.find(names_[i]);
      if (it == values_.end()) list.fail("missing chain joint '" + names_[i] + "'");
      q[static_cast<Eigen::Index>(i)] = it->second;
    }
    try {
      robot_.checkConfiguration(q);
    } catch (const Error& e) {
      throw Error(file_ + ": " + what_ + ": " + e.what());
    }
    return q;
  }

 private:
  const RobotModel& robot_;
  const std::string& file_;
  std::string what_;
  std::vector<std::string> names_;
  std::set<std::string> known_;
  std::map<std::string, double> values_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// PlanningScene

namespace {

/// The keys of each message type as MoveIt, its YAML tools and robowflex write them; any other
/// key is reported as ignored (one warning line per file), never dropped silently.
using KeyList = std::initializer_list<const char*>;
const KeyList kSceneKeys{"name",
                         "robot_state",
                         "robot_model_name",
                         "fixed_frame_transforms",
                         "allowed_collision_matrix",
                         "link_padding",
                         "link_scale",
                         "object_colors",
                         "world",
                         "is_diff"};
const KeyList kWorldKeys{"collision_objects", "octomap"};
const KeyList kRobotStateKeys{"joint_state", "multi_dof_joint_state", "attached_collision_objects",
                              "is_diff"};
const KeyList kAttachedKeys{"link_name", "object", "touch_links", "detach_posture", "weight"};
const KeyList kObjectKeys{
    "header",   "id",         "pose",   "type",        "primitives",     "primitive_poses",
    "meshes",   "mesh_poses", "planes", "plane_poses", "subframe_names", "subframe_poses",
    "operation"};
const KeyList kMeshKeys{"vertices", "triangles", "resource", "dimensions"};
const KeyList kAcmKeys{"entry_names", "entry_values", "default_entry_names",
                       "default_entry_values"};
const KeyList kTransformKeys{"header", "child_frame_id", "transform"};

/// A plane becomes a box this wide and long (m) ...
constexpr double kPlaneSlabSide_m = 10.0;
/// ... and this thick (m).
constexpr double kPlaneSlabThickness_m = 0.01;

std::string withoutLeadingSlash(const std::string& frame) {
  return !frame.empty() && frame[0] == '/' ? frame.substr(1) : frame;
}

bool nearIdentity(const Eigen::Isometry3d& t) {
  return t.translation().norm() < 1e-9 && (t.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-9;
}

/// What reading one scene file keeps beside the YAML: where relative mesh paths start, where
/// packages are searched, the fixed frames resolved to world, and the fields it ignored.
struct SceneContext {
  const std::string* file;
  std::string base_frame;
  std::filesystem::path dir;  ///< the YAML file's folder
  std::vector<std::string> package_paths;
  std::map<std::string, Eigen::Isometry3d> world_T_frame;  ///< from fixed_frame_transforms
  std::map<std::string, std::string> unconnected;          ///< frame -> its transform's field path
  std::vector<std::pair<std::string, std::string>> ignored;  ///< (field path, why; "" = unknown)

  void ignore(std::string path, std::string why) {
    ignored.emplace_back(std::move(path), std::move(why));
  }

  void noteUnknownKeys(const Field& f, KeyList known) {
    if (!f.node.IsMap()) return;
    for (const auto& entry : f.node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : describe(entry.first);
      const bool is_known =
          std::any_of(known.begin(), known.end(), [&](const char* k) { return key == k; });
      if (!is_known) ignore(f.path.empty() ? key : f.path + "/" + key, "");
    }
  }

  /// world_T_frame of an object's header frame: world and the base frame are the identity, other
  /// frames come from fixed_frame_transforms.
  Eigen::Isometry3d frameToWorld(const Field& frame_field, const std::string& frame,
                                 const std::string& id) const {
    if (acceptedFrame(frame, base_frame)) return Eigen::Isometry3d::Identity();
    const std::string name = withoutLeadingSlash(frame);
    if (const auto it = world_T_frame.find(name); it != world_T_frame.end()) return it->second;
    std::string why = " (there is no TF tree to resolve other frames)";
    if (const auto it = unconnected.find(name); it != unconnected.end()) {
      why =
          " (" + it->second + " gives it relative to a frame that no transform connects to world)";
    }
    frame_field.fail(
        "object '" + id + "' is in frame '" + frame + "'; expected 'world'" +
        (base_frame.empty() ? std::string() : ", the robot base frame '" + base_frame + "'") +
        " or a child frame of fixed_frame_transforms" + why);
  }
};

/// geometry_msgs/Transform {translation, rotation}; absent parts are the identity.
Eigen::Isometry3d transform(const Field& f) {
  if (!f.node.IsMap())
    f.fail("expected a transform {translation, rotation}, got " + describe(f.node));
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const Field translation = f.child("translation");
  if (translation.present()) out.translation() = point3(translation);
  out.linear() = orientation(f.child("rotation"));
  return out;
}

/// fixed_frame_transforms (geometry_msgs/TransformStamped, header/frame_id -> child_frame_id;
/// an absent header is 'world', as robowflex writes it), resolved to world in any order. fmp
/// takes world to be the robot base frame, so a transform between the two (or any other that
/// contradicts the frames known) is refused; a chain no transform connects to world is kept
/// aside and refused only when an object uses it.
void readFixedFrames(const Field& list, SceneContext& ctx) {
  struct Edge {
    Field field;
    std::string parent, child;
    Eigen::Isometry3d parent_T_child;
    bool done{false};
  };
  std::vector<Edge> edges;
  for (size_t i = 0; i < sequenceSize(list); ++i) {
    const Field f = list.item(i);
    if (!f.node.IsMap())
      f.fail("expected a geometry_msgs/TransformStamped, got " + describe(f.node));
    ctx.noteUnknownKeys(f, kTransformKeys);
    const Field parent = f.child("header").child("frame_id");
    const Field child = f.child("child_frame_id");
    if (!child.present()) child.fail("expected the child frame's name, got nothing");
    edges.push_back({f, parent.present() ? text(parent) : "world", text(child),
                     f.child("transform").present() ? transform(f.child("transform"))
                                                    : Eigen::Isometry3d::Identity()});
  }
  auto known = [&](const std::string& frame) -> std::optional<Eigen::Isometry3d> {
    if (acceptedFrame(frame, ctx.base_frame)) return Eigen::Isometry3d::Identity();
    const auto it = ctx.world_T_frame.find(withoutLeadingSlash(frame));
    if (it == ctx.world_T_frame.end()) return std::nullopt;
    return it->second;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (Edge& e : edges) {
      if (e.done) continue;
      const std::optional<Eigen::Isometry3d> world_T_parent = known(e.parent);
      const std::optional<Eigen::Isometry3d> world_T_child = known(e.child);
      if (world_T_parent && world_T_child) {
        const Eigen::Isometry3d mismatch =
            world_T_child->inverse() * *world_T_parent * e.parent_T_child;
        if (mismatch.translation().norm() > 1e-6 ||
            (mismatch.linear() - Eigen::Matrix3d::Identity()).norm() > 1e-6) {
          const bool roots =
              acceptedFrame(e.parent, ctx.base_frame) && acceptedFrame(e.child, ctx.base_frame);
          e.field.child("transform")
              .fail("'" + e.parent + "' -> '" + e.child + "' is " +
                    describe(e.field.child("transform").node) +
                    (roots ? "; fmp takes world to be the robot base frame, so this transform "
                             "must be the identity"
                           : "; it contradicts the transforms before it"));
        }
        e.done = true;
      } else if (world_T_parent) {
        ctx.world_T_frame[withoutLeadingSlash(e.child)] = *world_T_parent * e.parent_T_child;
        e.done = changed = true;
      } else if (world_T_child) {
        ctx.world_T_frame[withoutLeadingSlash(e.parent)] =
            *world_T_child * e.parent_T_child.inverse();
        e.done = changed = true;
      }
    }
  }
  for (const Edge& e : edges) {
    if (e.done) continue;
    ctx.unconnected.emplace(withoutLeadingSlash(e.child), e.field.path);
    ctx.unconnected.emplace(withoutLeadingSlash(e.parent), e.field.path);
  }
}

/// A package://, file:// or plain (absolute, or relative to the YAML file's folder) mesh
/// path as a file name; "" with `why` set when there is no such file.
std::string resolveResource(const std::string& uri, const SceneContext& ctx, std::string& why) {
  namespace fs = std::filesystem;
  const std::string kPackage = "package://";
  const std::string kFile = "file://";
  auto existing = [&](const fs::path& p) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.lexically_normal().string();
    why = "no such file " + p.lexically_normal().string();
    return std::string();
  };
  if (uri.rfind(kFile, 0) == 0) {
    const fs::path p(uri.substr(kFile.size()));
    return existing(p.is_absolute() ? p : ctx.dir / p);
  }
  if (uri.rfind(kPackage, 0) != 0) {
    if (const size_t scheme = uri.find("://"); scheme != std::string::npos) {
      why = "the scheme '" + uri.substr(0, scheme) + "://' is not supported (use package://, " +
            "file:// or a path)";
      return "";
    }
    const fs::path p(uri);
    return existing(p.is_absolute() ? p : ctx.dir / p);
  }
  const std::string rest = uri.substr(kPackage.size());
  const size_t slash = rest.find('/');
  const std::string package = rest.substr(0, slash);
  const std::string inner = slash == std::string::npos ? "" : rest.substr(slash + 1);
  std::vector<fs::path> dirs(ctx.package_paths.begin(), ctx.package_paths.end());
  auto addList = [&](const char* variable, const char* below) {
    const char* value = std::getenv(variable);
    if (value == nullptr) return;
    std::stringstream list(value);
    for (std::string entry; std::getline(list, entry, ':');) {
      if (!entry.empty()) dirs.push_back(fs::path(entry) / below);
    }
  };
  addList("ROS_PACKAGE_PATH", "");
  addList("AMENT_PREFIX_PATH", "share");
  for (fs::path d = fs::absolute(ctx.dir).lexically_normal();; d = d.parent_path()) {
    dirs.push_back(d);
    if (d == d.parent_path()) break;
  }
  std::error_code ec;
  for (const fs::path& d : dirs) {
    if (const fs::path c = d / package / inner; fs::is_regular_file(c, ec))
      return c.lexically_normal().string();
    const fs::path named = d.lexically_normal().filename().empty()
                               ? d.lexically_normal().parent_path().filename()
                               : d.lexically_normal().filename();
    if (const fs::path c = d / inner; named == package && fs::is_regular_file(c, ec))
      return c.lexically_normal().string();
  }
  why = "package '" + package + "' has no file '" + inner +
        "' in the package paths, ROS_PACKAGE_PATH, AMENT_PREFIX_PATH or the folders above " +
        *ctx.file;
  return "";
}

/// A mesh given by file (robowflex: `resource` and an optional scale `dimensions`).
Shape resourceMesh(const Field& f, SceneContext& ctx) {
  const Field resource = f.child("resource");
  const std::string uri = text(resource);
  std::string why;
  const std::string path = uri.empty() ? "" : resolveResource(uri, ctx, why);
  if (path.empty()) resource.fail("cannot load the mesh " + describe(resource.node) + ": " + why);
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  const Field dims = f.child("dimensions");
  if (dims.present()) {
    if (!dims.node.IsSequence() || dims.node.size() != 3)
      dims.fail("expected a scale [sx, sy, sz], got " + describe(dims.node));
    for (size_t k = 0; k < 3; ++k) {
      scale[static_cast<Eigen::Index>(k)] = number(dims.item(k));
      if (!(scale[static_cast<Eigen::Index>(k)] > 0))
        dims.fail("expected positive scale factors [sx, sy, sz], got " + describe(dims.node));
    }
  }
  for (const char* inline_key : {"vertices", "triangles"}) {
    if (f.child(inline_key).present())
      ctx.ignore(f.path + "/" + inline_key, "the mesh is read from its resource");
  }
  TriangleMesh mesh;
  try {
    mesh = loadMesh(path, scale);
  } catch (const Error& e) {
    resource.fail("cannot load the mesh " + describe(resource.node) + ": " + e.what());
  }
  return Mesh{std::make_shared<TriangleMesh>(std::move(mesh)), path};
}

/// A shape_msgs/Plane ({coef: [a, b, c, d]} or [a, b, c, d]: a x + b y + c z + d = 0, normal
/// (a, b, c)), in the frame `world_T_plane`, as a box. fmp has no unbounded shapes, and MoveIt
/// users give floors and walls as planes, so a plane becomes a 10 m x 10 m x 1 cm slab whose
/// top face lies in the plane, on the side the normal points away from (under a floor whose
/// normal is +z), centred below the point of the plane nearest the world (robot base) origin:
/// the plane is exact within 5 m of that point, beyond any arm's reach from its base.
Obstacle planeSlab(const Field& f, const Eigen::Isometry3d& world_T_plane) {
  const Field coef = f.node.IsMap() ? f.child("coef") : f;
  if (!coef.node.IsSequence() || coef.node.size() != 4)
    coef.fail("expected 4 plane coefficients [a, b, c, d], got " + describe(coef.node));
  const Eigen::Vector3d n(number(coef.item(0)), number(coef.item(1)), number(coef.item(2)));
  const double d = number(coef.item(3));
  if (n.norm() < 1e-12)
    coef.fail("expected a plane normal (a, b, c) that is not zero, got " + describe(coef.node));
  const Eigen::Vector3d normal = world_T_plane.linear() * n.normalized();
  const Eigen::Vector3d on_plane = world_T_plane * (-d / n.squaredNorm() * n);
  const Eigen::Vector3d nearest = normal.dot(on_plane) * normal;
  Obstacle o;
  o.shape = Box{Eigen::Vector3d(kPlaneSlabSide_m, kPlaneSlabSide_m, kPlaneSlabThickness_m)};
  o.base_T_shape = Eigen::Isometry3d::Identity();
  o.base_T_shape.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal).toRotationMatrix();
  o.base_T_shape.translation() = nearest - 0.5 * kPlaneSlabThickness_m * normal;
  return o;
}

/// The shapes of a moveit_msgs/CollisionObject: its primitives, meshes and planes, each placed
/// with world_T_frame times the object pose times its own pose, named "<id>" or "<id>/<k>".
std::vector<Obstacle> objectShapes(const Field& object, const std::string& id,
                                   const Eigen::Isometry3d& world_T_frame, SceneContext& ctx) {
  ctx.noteUnknownKeys(object, kObjectKeys);
  const Field object_pose = object.child("pose");
  const Eigen::Isometry3d world_T_object =
      world_T_frame * (object_pose.present() ? pose(object_pose) : Eigen::Isometry3d::Identity());
  std::vector<Obstacle> shapes;
  auto addShapes = [&](const char* list_key, const char* poses_key, char kind) {
    const Field list = object.child(list_key);
    const Field poses = object.child(poses_key);
    const size_t n = sequenceSize(list);
    const size_t np = sequenceSize(poses);
    if (poses.present() && np != n) {
      poses.fail("expected " + std::to_string(n) + " poses (one per entry of " + list_key +
                 "), got " + std::to_string(np));
    }
    for (size_t k = 0; k < n; ++k) {
      const Field entry = list.item(k);
      const Eigen::Isometry3d world_T_shape =
          world_T_object * (poses.present() ? pose(poses.item(k)) : Eigen::Isometry3d::Identity());
      if (kind == 'p') {
        shapes.push_back(planeSlab(entry, world_T_shape));
        continue;
      }
      Obstacle o;
      if (kind == 's') {
        o.shape = primitive(entry);
      } else {
        ctx.noteUnknownKeys(entry, kMeshKeys);
        o.shape = entry.node.IsMap() && entry.child("resource").present()
                      ? resourceMesh(entry, ctx)
                      : meshShape(entry, *ctx.file + ": " + id);
      }
      o.base_T_shape = world_T_shape;
      shapes.push_back(std::move(o));
    }
  };
  addShapes("primitives", "primitive_poses", 's');
  addShapes("meshes", "mesh_poses", 'm');
  addShapes("planes", "plane_poses", 'p');
  if (shapes.empty()) object.fail("object '" + id + "' has no primitives, meshes or planes");
  for (size_t k = 0; k < shapes.size(); ++k)
    shapes[k].name = shapes.size() == 1 ? id : id + "/" + std::to_string(k);
  return shapes;
}

/// Names the parts of a scene fmp reads but cannot honour (ctx.ignore), leaving harmless ones
/// (empty lists, zero padding, unit scale, identity joints) alone.
void noteUnhonoured(const Field& root, SceneContext& ctx) {
  const Field padding = root.child("link_padding");
  for (size_t i = 0; i < sequenceSize(padding); ++i) {
    const Field p = padding.item(i).child("padding");
    if (p.present() && number(p) != 0.0) {
      ctx.ignore("link_padding", "links are not padded");
      break;
    }
  }
  const Field scale = root.child("link_scale");
  for (size_t i = 0; i < sequenceSize(scale); ++i) {
    const Field s = scale.item(i).child("scale");
    if (s.present() && number(s) != 1.0) {
      ctx.ignore("link_scale", "links are not scaled");
      break;
    }
  }
  if (sequenceSize(root.child("object_colors")) > 0)
    ctx.ignore("object_colors", "colours are not stored");
  const Field octomap = root.child("world").child("octomap");
  if (octomap.present()) {
    const Field data = octomap.child("octomap").child("data");
    if ((data.node.IsSequence() && data.node.size() > 0) ||
        (data.node.IsScalar() && !data.node.Scalar().empty())) {
      ctx.ignore("world/octomap", "octrees are not imported");
    }
  }
  const Field joints = root.child("robot_state").child("multi_dof_joint_state");
  if (joints.present()) {
    const Field names = joints.child("joint_names");
    const Field transforms = joints.child("transforms");
    bool identity = true;
    for (size_t i = 0; i < sequenceSize(transforms); ++i)
      identity = identity && nearIdentity(transform(transforms.item(i)));
    if (sequenceSize(names) > 0 && !identity) {
      std::string list;
      for (size_t i = 0; i < sequenceSize(names); ++i)
        list += (list.empty() ? "'" : ", '") + text(names.item(i)) + "'";
      ctx.ignore("robot_state/multi_dof_joint_state",
                 list + " not at the identity; objects are placed relative to the robot base");
    }
  }
}

}  // namespace

ImportedScene readMoveItScene(const std::string& yaml_path, const std::string& base_frame,
                              const std::vector<std::string>& package_paths) {
  const Field root{&yaml_path, "", loadYaml(yaml_path)};
  if (!root.node.IsMap())
    root.fail("expected a moveit_msgs/PlanningScene mapping, got " + describe(root.node));
  SceneContext ctx{
      &yaml_path, base_frame, std::filesystem::path(yaml_path).parent_path(), package_paths, {},
      {},         {}};
  ctx.noteUnknownKeys(root, kSceneKeys);
  ImportedScene out;
  const Field name = root.child("name");
  if (name.present()) out.name = text(name);
  readFixedFrames(root.child("fixed_frame_transforms"), ctx);
  const Field world = root.child("world");
  if (world.present() && !world.node.IsMap())
    world.fail("expected a mapping, got " + describe(world.node));
  ctx.noteUnknownKeys(world, kWorldKeys);
  const Field objects = world.child("collision_objects");
  const size_t count = sequenceSize(objects);
  std::set<std::string> ids;
  for (size_t i = 0; i < count; ++i) {
    const Field object = objects.item(i);
    if (!object.node.IsMap())
      object.fail("expected a collision object, got " + describe(object.node));
    const Field id_field = object.child("id");
    const std::string id = id_field.present() ? text(id_field) : "object_" + std::to_string(i);
    if (!ids.insert(id).second) id_field.fail("object id '" + id + "' is used twice");

    const Field frame_field = object.child("header").child("frame_id");
    const std::string frame = frame_field.present() ? text(frame_field) : "";
    const Eigen::Isometry3d world_T_frame = ctx.frameToWorld(frame_field, frame, id);
    if (!frame.empty() && out.frame.empty()) out.frame = frame;

    const Field operation = object.child("operation");
    if (operation.present()) {
      const std::string op = lower(text(operation));
      if (op != "0" && op != "add" && op != "+" && op != "2" && op != "append") {
        operation.fail("object '" + id + "': only ADD (0) and APPEND (2) can be imported, got " +
                       describe(operation.node));
      }
    }

    for (Obstacle& o : objectShapes(object, id, world_T_frame, ctx))
      out.obstacles.push_back(std::move(o));
  }

  // Held bodies: robot_state/attached_collision_objects, each in its link's frame.
  const Field robot_state = root.child("robot_state");
  ctx.noteUnknownKeys(robot_state, kRobotStateKeys);
  const Field held = robot_state.child("attached_collision_objects");
  for (size_t i = 0; i < sequenceSize(held); ++i) {
    const Field a = held.item(i);
    if (!a.node.IsMap()) a.fail("expected an attached collision object, got " + describe(a.node));
    ctx.noteUnknownKeys(a, kAttachedKeys);
    const std::string link = text(a.child("link_name"));
    const Field object = a.child("object");
    if (!object.node.IsMap())
      object.fail("expected a collision object, got " + describe(object.node));
    const Field id_field = object.child("id");
    const std::string id = id_field.present() ? text(id_field) : "attached_" + std::to_string(i);
    if (!ids.insert(id).second) id_field.fail("object id '" + id + "' is used twice");
    const Field frame_field = object.child("header").child("frame_id");
    if (frame_field.present() && !text(frame_field).empty() && text(frame_field) != link) {
      frame_field.fail("held object '" + id + "' is given in frame '" + text(frame_field) +
                       "'; expected its link '" + link +
                       "' (there is no TF tree to resolve other frames)");
    }
    std::vector<std::string> touch;
    const Field touch_links = a.child("touch_links");
    for (size_t k = 0; k < sequenceSize(touch_links); ++k)
      touch.push_back(text(touch_links.item(k)));
    for (Obstacle& o : objectShapes(object, id, Eigen::Isometry3d::Identity(), ctx)) {
      o.attached_link = link;
      o.allowed_links = touch;
      out.obstacles.push_back(std::move(o));
    }
  }
  if (out.frame.empty()) out.frame = "world";

  const Field acm = root.child("allowed_collision_matrix");
  if (acm.present()) {
    if (!acm.node.IsMap())
      acm.fail("expected {entry_names, entry_values, ...}, got " + describe(acm.node));
    ctx.noteUnknownKeys(acm, kAcmKeys);
    auto boolean = [](const Field& f) {
      if (!f.node.IsScalar()) f.fail("expected true or false, got " + describe(f.node));
      const std::string v = lower(f.node.Scalar());
      if (v == "true" || v == "1") return true;
      if (v == "false" || v == "0") return false;
      f.fail("expected true or false, got " + describe(f.node));
    };
    const Field names = acm.child("entry_names");
    const Field values = acm.child("entry_values");
    const size_t n = sequenceSize(names);
    if (sequenceSize(values) != n) {
      values.fail("expected " + std::to_string(n) + " rows (one per entry name), got " +
                  std::to_string(sequenceSize(values)));
    }
    for (size_t a = 0; a < n; ++a) {
      // A row is a moveit_msgs/AllowedCollisionEntry ({enabled: [...]}, as MoveIt's message
      // YAML and fmp write it) or the plain list of booleans (as robowflex and MotionBenchMaker
      // write it).
      Field row = values.item(a);
      if (row.node.IsMap()) {
        ctx.noteUnknownKeys(row, {"enabled"});
        row = row.child("enabled");
      } else if (!row.node.IsSequence()) {
        row.fail("expected a row of " + std::to_string(n) +
                 " booleans ([...] or {enabled: [...]}), got " + describe(row.node));
      }
      if (sequenceSize(row) != n)
        row.fail("expected " + std::to_string(n) + " values, got " + describe(row.node));
      for (size_t b = a + 1; b < n; ++b) {
        if (boolean(row.item(b)))
          out.allowed_pairs.emplace_back(text(names.item(a)), text(names.item(b)));
      }
    }
    const Field default_names = acm.child("default_entry_names");
    const Field default_values = acm.child("default_entry_values");
    if (sequenceSize(default_values) != sequenceSize(default_names)) {
      default_values.fail("expected " + std::to_string(sequenceSize(default_names)) +
                          " values (one per default entry name), got " +
                          std::to_string(sequenceSize(default_values)));
    }
    for (size_t k = 0; k < sequenceSize(default_names); ++k) {
      if (boolean(default_values.item(k)))
        out.allowed_everywhere.push_back(text(default_names.item(k)));
    }
  }

  noteUnhonoured(root, ctx);
  if (!ctx.ignored.empty()) {
    std::string line;
    for (const auto& [path, why] : ctx.ignored) {
      out.ignored_fields.push_back(path);
      line += (line.empty() ? "" : ", ") + path + (why.empty() ? "" : " (" + why + ")");
    }
    spdlog::warn("{}: ignored fields: {}", yaml_path, line);
  }
  return out;
}

std::vector<std::string> allowMoveItContacts(ImportedScene& scene, const RobotModel& robot) {
  // Object id -> its obstacles ("id" or "id/k").
  std::map<std::string, std::vector<size_t>> objects;
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    const std::string& name = scene.obstacles[i].name;
    const size_t slash = name.rfind('/');
    const bool part =
        slash != std::string::npos &&
        std::all_of(name.begin() + static_cast<long>(slash) + 1, name.end(),
                    [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
    objects[part ? name.substr(0, slash) : name].push_back(i);
    if (part) objects[name].push_back(i);
  }
  std::set<std::string> unknown;
  auto allow = [&](const std::string& link, const std::string& object) {
    for (size_t i : objects[object]) {
      std::vector<std::string>& links = scene.obstacles[i].allowed_links;
      if (std::find(links.begin(), links.end(), link) == links.end()) links.push_back(link);
    }
  };
  auto isLink = [&](const std::string& name) { return robot.findLink(name) >= 0; };
  auto isObject = [&](const std::string& name) { return objects.count(name) > 0; };
  for (const auto& [a, b] : scene.allowed_pairs) {
    for (const std::string* name : {&a, &b}) {
      if (!isLink(*name) && !isObject(*name)) unknown.insert(*name);
    }
    if (isLink(a) && isObject(b)) allow(a, b);
    if (isLink(b) && isObject(a)) allow(b, a);
  }
  for (const std::string& name : scene.allowed_everywhere) {
    if (isObject(name)) {
      for (const Link& l : robot.links()) allow(l.name, name);
    } else if (isLink(name)) {
      for (const auto& [object, _] : objects) allow(name, object);
    } else {
      unknown.insert(name);
    }
  }
  for (Obstacle& o : scene.obstacles) std::sort(o.allowed_links.begin(), o.allowed_links.end());
  return {unknown.begin(), unknown.end()};
}

/// The tip pose a position + orientation constraint pair asks for.
static Eigen::Isometry3d poseGoal(const Field& positions, const Field& orientations,
                                  const RobotModel& robot, const Eigen::VectorXd& start) {
  if (sequenceSize(positions) != 1)
    positions.fail("a pose goal needs exactly one position constraint, got " +
                   describe(positions.node));
  if (sequenceSize(orientations) != 1) {
    orientations.fail("a pose goal needs exactly one orientation constraint, got " +
                      describe(orientations.node));
  }
  const Field pc = positions.item(0);
  const Field oc = orientations.item(0);
  const std::string link = text(pc.child("link_name"));
  if (text(oc.child("link_name")) != link) {
    oc.child("link_name")
        .fail("expected the position constraint's link '" + link + "', got " +
              describe(oc.child("link_name").node));
  }
  const int link_index = robot.findLink(link);
  if (link_index < 0)
    pc.child("link_name")
        .fail("unknown link '" + link + "' (robot '" + robot.name() + "' has no such link)");
  const int tip = robot.tipLink();
  if (robot.links()[static_cast<size_t>(link_index)].body !=
      robot.links()[static_cast<size_t>(tip)].body) {
    pc.child("link_name")
        .fail("link '" + link + "' does not move with the tip '" + linkName(robot, tip) +
              "' (pose goals are solved for the tip)");
  }
  for (const Field& c : {pc, oc}) {
    const Field frame = c.child("header").child("frame_id");
    if (frame.present() && !acceptedFrame(text(frame), linkName(robot, robot.baseLink()))) {
      frame.fail("expected the robot base frame or world, got " + describe(frame.node));
    }
  }
  const Field region_poses = pc.child("constraint_region").child("primitive_poses");
  if (sequenceSize(region_poses) == 0)
    region_poses.fail("expected the target region's pose, got " + describe(region_poses.node));
  const Eigen::Vector3d target = pose(region_poses.item(0)).translation();
  const Field offset_field = pc.child("target_point_offset");
  const Eigen::Vector3d offset =
      offset_field.present() ? point3(offset_field) : Eigen::Vector3d::Zero();
  Eigen::Isometry3d link_pose = Eigen::Isometry3d::Identity();
  link_pose.linear() = orientation(oc.child("orientation"));
  link_pose.translation() = target - link_pose.linear() * offset;
  // The tip pose, through the rigid link -> tip transform (any configuration shows it).
  KinematicsData data(robot);
  forwardKinematics(robot, data, start);
  const Eigen::Isometry3d link_T_tip = data.base_T_link[static_cast<size_t>(link_index)].inverse() *
                                       data.base_T_link[static_cast<size_t>(tip)];
  return link_pose * link_T_tip;
}

ImportedRequest readMoveItRequest(const std::string& yaml_path, const RobotModel& robot) {
  const Field root{&yaml_path, "", loadYaml(yaml_path)};
  if (!root.node.IsMap())
    root.fail("expected a moveit_msgs/MotionPlanRequest mapping, got " + describe(root.node));
  ImportedRequest out;

  const Field joint_state = root.child("start_state").child("joint_state");
  if (!joint_state.node.IsMap())
    joint_state.fail("expected {name, position}, got " + describe(joint_state.node));
  const Field names = joint_state.child("name");
  const Field positions = joint_state.child("position");
  const size_t n = sequenceSize(names);
  if (sequenceSize(positions) != n) {
    positions.fail("expected " + std::to_string(n) + " positions (one per name), got " +
                   std::to_string(sequenceSize(positions)));
  }
  JointCollector start(robot, yaml_path, "start_state");
  for (size_t i = 0; i < n; ++i) start.add(names.item(i), number(positions.item(i)));
  out.start = start.finish(names);

  const Field goals = root.child("goal_constraints");
  if (sequenceSize(goals) == 0)
    goals.fail("expected at least one constraint set, got " + describe(goals.node));
  if (goals.node.size() > 1) {
    spdlog::warn("{}: goal_constraints: {} sets given, only the first is imported", yaml_path,
                 goals.node.size());
  }
  const Field goal = goals.item(0);
  if (sequenceSize(goal.child("visibility_constraints")) > 0) {
    spdlog::warn("{}: {}/visibility_constraints: ignored", yaml_path, goal.path);
  }
  const Field constraints = goal.child("joint_constraints");
  const size_t nc = sequenceSize(constraints);
  const Field positions_c = goal.child("position_constraints");
  const Field orientations_c = goal.child("orientation_constraints");
  if (nc == 0 && (sequenceSize(positions_c) > 0 || sequenceSize(orientations_c) > 0)) {
    out.goal_pose = poseGoal(positions_c, orientations_c, robot, out.start);
    out.goal_ik = poseGoalConfiguration(robot, *out.goal_pose, out.start, yaml_path);
    out.goal = out.goal_ik->result.q;
    return out;
  }
  for (const char* other : {"position_constraints", "orientation_constraints"}) {
    if (sequenceSize(goal.child(other)) > 0) {
      spdlog::warn("{}: {}/{}: ignored beside joint constraints", yaml_path, goal.path, other);
    }
  }
  if (nc == 0)
    constraints.fail(
        "expected joint constraints, or position and orientation constraints, got nothing");
  JointCollector target(robot, yaml_path, "goal_constraints/0");
  for (size_t i = 0; i < nc; ++i) {
    const Field c = constraints.item(i);
    if (!c.node.IsMap()) c.fail("expected {joint_name, position, ...}, got " + describe(c.node));
    target.add(c.child("joint_name"), number(c.child("position")));
  }
  out.goal = target.finish(constraints);
  return out;
}

IkChoice scene_io_detail::poseGoalConfiguration(const RobotModel& robot,
                                                const Eigen::Isometry3d& tip_goal,
                                                const Eigen::VectorXd& start,
                                                const std::string& source) {
  Rng rng(deriveSeed(0x1c0ffee, {0}));
  IkChoice choice = solveIkChoice(robot, tip_goal, start, rng, {});
  if (choice.result.status != IkStatus::Solved) {
    throw Error(source + ": goal_constraints/0: no IK solution reaches the goal pose (best " +
                std::to_string(choice.result.position_error_m * 100) + " cm, " +
                std::to_string(choice.result.rotation_error_rad) + " rad off, " +
                std::to_string(choice.attempts) + " IK runs)");
  }
  return choice;
}

namespace {

void emitPose(YAML::Emitter& out, const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  out << YAML::BeginMap;
  out << YAML::Key << "position" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "x"
      << YAML::Value << t.translation().x() << YAML::Key << "y" << YAML::Value
      << t.translation().y() << YAML::Key << "z" << YAML::Value << t.translation().z()
      << YAML::EndMap;
  out << YAML::Key << "orientation" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
      << "x" << YAML::Value << q.x() << YAML::Key << "y" << YAML::Value << q.y() << YAML::Key << "z"
      << YAML::Value << q.z() << YAML::Key << "w" << YAML::Value << q.w() << YAML::EndMap;
  out << YAML::EndMap;
}

void emitMesh(YAML::Emitter& out, const TriangleMesh& m) {
  out << YAML::BeginMap << YAML::Key << "vertices" << YAML::Value << YAML::BeginSeq;
  for (const Eigen::Vector3d& v : m.vertices) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "x" << YAML::Value << v.x() << YAML::Key
        << "y" << YAML::Value << v.y() << YAML::Key << "z" << YAML::Value << v.z() << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::Key << "triangles" << YAML::Value << YAML::BeginSeq;
  for (const Eigen::Vector3i& f : m.faces) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "vertex_indices" << YAML::Value
        << YAML::Flow << YAML::BeginSeq << f[0] << f[1] << f[2] << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
}

void writeText(const std::string& path, const std::string& header, const YAML::Emitter& out) {
  if (!out.good()) throw Error(path + ": cannot write YAML: " + out.GetLastError());
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp);
    if (!file) throw Error(path + ": cannot write the file");
    file << header << out.c_str() << "\n";
    if (!file) throw Error(path + ": cannot write the file");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

ExportedMoveIt exportMoveIt(db::Database& db, int64_t problem_id, const RobotModel& robot,
                            const std::string& out_dir) {
  const Problem problem = loadProblem(db, problem_id);
  const Scene scene = loadScene(db, problem.scene_id);
  robot.checkConfiguration(problem.start);
  robot.checkConfiguration(problem.goal);
  if (scene.obstacles.empty()) {
    throw Error(db.path() + ": problem " + std::to_string(problem_id) + ": scene " +
                std::to_string(problem.scene_id) +
                " has no obstacles to export (a scene given only as a mesh or point cloud)");
  }
  std::filesystem::create_directories(out_dir);
  char number[32];
  std::snprintf(number, sizeof number, "%04lld", static_cast<long long>(problem_id));
  ExportedMoveIt files{
      (std::filesystem::path(out_dir) / ("scene" + std::string(number) + ".yaml")).string(),
      (std::filesystem::path(out_dir) / ("request" + std::string(number) + ".yaml")).string()};
  const std::string base = linkName(robot, robot.baseLink());
  const std::string header = "# written by fmp export moveit from " + db.path() + ", problem " +
                             std::to_string(problem_id) + " (family " + problem.family + ")\n";

  YAML::Emitter sc;
  sc.SetDoublePrecision(17);
  sc << YAML::BeginMap << YAML::Key << "name" << YAML::Value
     << ("fmp_problem_" + std::string(number));
  sc << YAML::Key << "robot_model_name" << YAML::Value << robot.name() << YAML::Key << "is_diff"
     << YAML::Value << true;
  sc << YAML::Key << "world" << YAML::Value << YAML::BeginMap << YAML::Key << "collision_objects"
     << YAML::Value << YAML::BeginSeq;
  std::set<std::string> ids;
  std::vector<std::pair<std::string, std::string>>
      allowed_pairs;  // (link, object id) of the matrix
  auto emitObject = [&](const Obstacle& o, size_t i, const std::string& frame) {
    // MoveIt object ids are unique; generated scenes repeat part names ("table/leg").
    std::string id = o.name.empty() ? "object_" + std::to_string(i) : o.name;
    if (!ids.insert(id).second) {
      id += "_" + std::to_string(i);
      ids.insert(id);
    }
    if (!o.attached()) {
      for (const std::string& link : o.allowed_links) allowed_pairs.emplace_back(link, id);
    }
    sc << YAML::BeginMap << YAML::Key << "id" << YAML::Value << id;
    sc << YAML::Key << "header" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
       << "frame_id" << YAML::Value << frame << YAML::EndMap;
    sc << YAML::Key << "pose" << YAML::Value;
    emitPose(sc, o.base_T_shape);
    const bool primitive = std::holds_alternative<Box>(o.shape) ||
                           std::holds_alternative<Sphere>(o.shape) ||
                           std::holds_alternative<Cylinder>(o.shape);
    if (primitive) {
      sc << YAML::Key << "primitives" << YAML::Value << YAML::BeginSeq << YAML::Flow
         << YAML::BeginMap;
      if (const auto* b = std::get_if<Box>(&o.shape)) {
        sc << YAML::Key << "type" << YAML::Value << "box" << YAML::Key << "dimensions"
           << YAML::Value << YAML::Flow << YAML::BeginSeq << b->size_m.x() << b->size_m.y()
           << b->size_m.z() << YAML::EndSeq;
      } else if (const auto* p = std::get_if<Sphere>(&o.shape)) {
        sc << YAML::Key << "type" << YAML::Value << "sphere" << YAML::Key << "dimensions"
           << YAML::Value << YAML::Flow << YAML::BeginSeq << p->radius_m << YAML::EndSeq;
      } else {
        const auto& c = std::get<Cylinder>(o.shape);
        sc << YAML::Key << "type" << YAML::Value << "cylinder" << YAML::Key << "dimensions"
           << YAML::Value << YAML::Flow << YAML::BeginSeq << c.length_m << c.radius_m
           << YAML::EndSeq;  // [height, radius]
      }
      sc << YAML::EndMap << YAML::EndSeq;
      sc << YAML::Key << "primitive_poses" << YAML::Value << YAML::BeginSeq;
      emitPose(sc, Eigen::Isometry3d::Identity());
      sc << YAML::EndSeq;
    } else {
      const auto* m = std::get_if<Mesh>(&o.shape);
      const TriangleMesh mesh = m ? *m->mesh : tessellate(o.shape, 24);
      sc << YAML::Key << "meshes" << YAML::Value << YAML::BeginSeq;
      emitMesh(sc, mesh);
      sc << YAML::EndSeq << YAML::Key << "mesh_poses" << YAML::Value << YAML::BeginSeq;
      emitPose(sc, Eigen::Isometry3d::Identity());
      sc << YAML::EndSeq;
    }
    sc << YAML::Key << "operation" << YAML::Value << "add" << YAML::EndMap;
  };
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    if (!scene.obstacles[i].attached()) emitObject(scene.obstacles[i], i, base);
  }
  sc << YAML::EndSeq << YAML::EndMap;
  bool any_held = false;
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    const Obstacle& o = scene.obstacles[i];
    if (!o.attached()) continue;
    if (!any_held) {
      sc << YAML::Key << "robot_state" << YAML::Value << YAML::BeginMap << YAML::Key
         << "attached_collision_objects" << YAML::Value << YAML::BeginSeq;
      any_held = true;
    }
    sc << YAML::BeginMap << YAML::Key << "link_name" << YAML::Value << o.attached_link << YAML::Key
       << "object" << YAML::Value;
    emitObject(o, i, o.attached_link);
    sc << YAML::Key << "touch_links" << YAML::Value << YAML::Flow << o.allowed_links
       << YAML::EndMap;
  }
  if (any_held) sc << YAML::EndSeq << YAML::EndMap;
  if (!allowed_pairs.empty()) {
    std::vector<std::string> names;
    for (const auto& [a, b] : allowed_pairs) {
      for (const std::string* n : {&a, &b}) {
        if (std::find(names.begin(), names.end(), *n) == names.end()) names.push_back(*n);
      }
    }
    sc << YAML::Key << "allowed_collision_matrix" << YAML::Value << YAML::BeginMap << YAML::Key
       << "entry_names" << YAML::Value << YAML::Flow << names << YAML::Key << "entry_values"
       << YAML::Value << YAML::BeginSeq;
    for (const std::string& a : names) {
      std::vector<bool> row;
      for (const std::string& b : names) {
        row.push_back(std::find(allowed_pairs.begin(), allowed_pairs.end(), std::make_pair(a, b)) !=
                          allowed_pairs.end() ||
                      std::find(allowed_pairs.begin(), allowed_pairs.end(), std::make_pair(b, a)) !=
                          allowed_pairs.end());
      }
      sc << YAML::Flow << YAML::BeginMap << YAML::Key << "enabled" << YAML::Value << YAML::Flow
         << row << YAML::EndMap;
    }
    sc << YAML::EndSeq << YAML::EndMap;
  }
  sc << YAML::EndMap;
  writeText(files.scene_yaml, header, sc);

  const std::vector<std::string> names = robot.chainJointNames();
  YAML::Emitter rq;
  rq.SetDoublePrecision(17);
  rq << YAML::BeginMap << YAML::Key << "group_name" << YAML::Value << "manipulator";
  rq << YAML::Key << "start_state" << YAML::Value << YAML::BeginMap << YAML::Key << "joint_state"
     << YAML::Value << YAML::BeginMap;
  rq << YAML::Key << "header" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
     << "frame_id" << YAML::Value << base << YAML::EndMap;
  rq << YAML::Key << "name" << YAML::Value << YAML::Flow << names;
  rq << YAML::Key << "position" << YAML::Value << YAML::Flow
     << std::vector<double>(problem.start.data(), problem.start.data() + problem.start.size());
  rq << YAML::EndMap << YAML::EndMap;
  rq << YAML::Key << "goal_constraints" << YAML::Value << YAML::BeginSeq << YAML::BeginMap
     << YAML::Key << "name" << YAML::Value << "goal" << YAML::Key << "joint_constraints"
     << YAML::Value << YAML::BeginSeq;
  for (size_t j = 0; j < names.size(); ++j) {
    rq << YAML::Flow << YAML::BeginMap << YAML::Key << "joint_name" << YAML::Value << names[j]
       << YAML::Key << "position" << YAML::Value << problem.goal[static_cast<Eigen::Index>(j)]
       << YAML::Key << "tolerance_above" << YAML::Value << 0.001 << YAML::Key << "tolerance_below"
       << YAML::Value << 0.001 << YAML::Key << "weight" << YAML::Value << 1.0 << YAML::EndMap;
  }
  rq << YAML::EndSeq << YAML::EndMap << YAML::EndSeq << YAML::EndMap;
  writeText(files.request_yaml, header, rq);
  return files;
}

}  // namespace fmp::generator
