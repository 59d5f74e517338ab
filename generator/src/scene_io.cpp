// Scene export through assimp and import of MoveIt YAML scenes/requests and mesh files.
#include "fmp/generator/scene_io.h"

#include <assimp/material.h>
#include <assimp/scene.h>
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

namespace fmp::generator {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---------------------------------------------------------------------------------------------
// Export

/// One part of an exported file: triangles or points, all in the base frame.
struct ExportPart {
  std::string name;
  TriangleMesh mesh;                    ///< triangles (empty for a point part)
  std::vector<Eigen::Vector3f> points;  ///< points (empty for a triangle part)
  aiColor4D colour;
};

aiVector3D toAi(const Eigen::Vector3d& v) {
  return aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()),
                    static_cast<ai_real>(v.z()));
}

/// Triangles are written per corner (3 vertices per face) with the face normal, so that every
/// viewer shades them flat instead of smoothing across the box edges of shared vertices.
aiMesh* triangleMesh(const ExportPart& part, unsigned material) {
  auto* out = new aiMesh();
  out->mName = aiString(part.name);
  out->mMaterialIndex = material;
  out->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  const size_t faces = part.mesh.faces.size();
  out->mNumVertices = static_cast<unsigned>(3 * faces);
  out->mVertices = new aiVector3D[out->mNumVertices];
  out->mNormals = new aiVector3D[out->mNumVertices];
  out->mColors[0] = new aiColor4D[out->mNumVertices];
  out->mNumFaces = static_cast<unsigned>(faces);
  out->mFaces = new aiFace[out->mNumFaces];
  for (size_t f = 0; f < faces; ++f) {
    const Eigen::Vector3i& t = part.mesh.faces[f];
    const Eigen::Vector3d& a = part.mesh.vertices[static_cast<size_t>(t[0])];
    const Eigen::Vector3d& b = part.mesh.vertices[static_cast<size_t>(t[1])];
    const Eigen::Vector3d& c = part.mesh.vertices[static_cast<size_t>(t[2])];
    Eigen::Vector3d n = (b - a).cross(c - a);
    n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
    aiFace& face = out->mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3];
    for (unsigned k = 0; k < 3; ++k) {
      const unsigned v = static_cast<unsigned>(3 * f) + k;
      out->mVertices[v] = toAi(part.mesh.vertices[static_cast<size_t>(t[static_cast<int>(k)])]);
      out->mNormals[v] = toAi(n);
      out->mColors[0][v] = part.colour;
      face.mIndices[k] = v;
    }
  }
  return out;
}

aiMesh* pointMesh(const ExportPart& part, unsigned material) {
  auto* out = new aiMesh();
  out->mName = aiString(part.name);
  out->mMaterialIndex = material;
  out->mPrimitiveTypes = aiPrimitiveType_POINT;
  out->mNumVertices = static_cast<unsigned>(part.points.size());
  out->mVertices = new aiVector3D[out->mNumVertices];
  out->mColors[0] = new aiColor4D[out->mNumVertices];
  out->mNumFaces = out->mNumVertices;
  out->mFaces = new aiFace[out->mNumFaces];
  for (unsigned i = 0; i < out->mNumVertices; ++i) {
    const Eigen::Vector3f& p = part.points[i];
    out->mVertices[i] = aiVector3D(p.x(), p.y(), p.z());
    out->mColors[0][i] = part.colour;
    out->mFaces[i].mNumIndices = 1;
    out->mFaces[i].mIndices = new unsigned[1]{i};
  }
  return out;
}

aiMaterial* material(const ExportPart& part) {
  auto* m = new aiMaterial();
  const aiString name(part.name);
  m->AddProperty(&name, AI_MATKEY_NAME);
  const aiColor3D diffuse(part.colour.r, part.colour.g, part.colour.b);
  m->AddProperty(&diffuse, 1, AI_MATKEY_COLOR_DIFFUSE);
  m->AddProperty(&part.colour, 1, AI_MATKEY_BASE_COLOR);
  return m;
}

const char* exporterId(ExportFormat format) {
  switch (format) {
    case ExportFormat::Gltf:
      return "gltf2";
    case ExportFormat::Glb:
      return "glb2";
    case ExportFormat::Obj:
      return "obj";
    case ExportFormat::Ply:
      return "ply";
  }
  return "gltf2";
}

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

// ---------------------------------------------------------------------------------------------
// Importers

const std::string& linkName(const RobotModel& robot, int link) {
  return robot.links()[static_cast<size_t>(link)].name;
}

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
  return "fnv1a64:" + contentHash(bytes.str());
}

nlohmann::json optionsJson(const ImportOptions& options) {
  return {{"family", options.family},
          {"split", options.split},
          {"points", options.points},
          {"seed", options.seed}};
}

nlohmann::json robotJson(const RobotModel& robot) {
  return {{"name", robot.name()},
          {"urdf", robot.source()},
          {"urdf_hash", contentHash(robot.urdfText())}};
}

}  // namespace

// ---------------------------------------------------------------------------------------------

ExportFormat exportFormatFromName(const std::string& name) {
  const std::string n = lower(name);
  if (n == "gltf" || n == "gltf2") return ExportFormat::Gltf;
  if (n == "glb" || n == "glb2") return ExportFormat::Glb;
  if (n == "obj") return ExportFormat::Obj;
  if (n == "ply") return ExportFormat::Ply;
  throw Error("export format: expected gltf, glb, obj or ply, got '" + name + "'");
}

const char* exportFormatName(ExportFormat format) {
  switch (format) {
    case ExportFormat::Gltf:
      return "gltf";
    case ExportFormat::Glb:
      return "glb";
    case ExportFormat::Obj:
      return "obj";
    case ExportFormat::Ply:
      return "ply";
  }
  return "gltf";
}

void exportScene(const Scene& scene, const std::string& path, ExportFormat format,
                 const RobotModel* robot, const Eigen::VectorXd* robot_q, bool with_points) {
  if ((robot == nullptr) != (robot_q == nullptr)) {
    throw Error(path + ": exporting the robot needs both a robot model and a configuration");
  }
  std::vector<ExportPart> parts;
  ExportPart surface{"scene",
                     scene.mesh.faces.empty() ? obstaclesMesh(scene.obstacles) : scene.mesh,
                     {},
                     aiColor4D(0.7f, 0.7f, 0.7f, 1.0f)};
  if (!surface.mesh.faces.empty()) parts.push_back(std::move(surface));
  if (with_points && !scene.points.empty()) {
    parts.push_back({"points", {}, scene.points, aiColor4D(0.1f, 0.4f, 0.9f, 1.0f)});
  }
  if (robot != nullptr) {
    KinematicsData data(*robot);
    try {
      forwardKinematics(*robot, data, *robot_q);
    } catch (const Error& e) {
      throw Error(path + ": robot configuration: " + e.what());
    }
    ExportPart body{"robot", {}, {}, aiColor4D(0.95f, 0.55f, 0.1f, 1.0f)};
    for (size_t l = 0; l < robot->links().size(); ++l) {
      for (const PlacedShape& s : robot->links()[l].collision) {
        appendTransformed(body.mesh, tessellate(s.shape), data.base_T_link[l] * s.parent_T_shape);
      }
    }
    if (body.mesh.faces.empty()) {
      spdlog::warn("{}: robot '{}' has no collision geometry; no robot node written", path,
                   robot->name());
    } else {
      parts.push_back(std::move(body));
    }
  }
  if (parts.empty()) throw Error(path + ": the scene has no obstacles, mesh or points to export");

  auto out = std::make_unique<aiScene>();
  const unsigned n = static_cast<unsigned>(parts.size());
  out->mNumMeshes = n;
  out->mMeshes = new aiMesh*[n];
  out->mNumMaterials = n;
  out->mMaterials = new aiMaterial*[n];
  out->mRootNode = new aiNode("base");
  out->mRootNode->mNumChildren = n;
  out->mRootNode->mChildren = new aiNode*[n];
  for (unsigned i = 0; i < n; ++i) {
    const ExportPart& part = parts[i];
    out->mMeshes[i] = part.points.empty() ? triangleMesh(part, i) : pointMesh(part, i);
    out->mMaterials[i] = material(part);
    auto* node = new aiNode(part.name);
    node->mParent = out->mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{i};
    out->mRootNode->mChildren[i] = node;
  }
  if (format == ExportFormat::Gltf || format == ExportFormat::Glb) {
    // glTF is +Y up: (x, y, z)_base -> (x, z, -y)_gltf.
    out->mRootNode->mTransformation = aiMatrix4x4(1, 0, 0, 0,   //
                                                  0, 0, 1, 0,   //
                                                  0, -1, 0, 0,  //
                                                  0, 0, 0, 1);
  }
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error(path + ": directory " + parent.string() + " does not exist");
  }
  Assimp::Exporter exporter;
  if (exporter.Export(out.get(), exporterId(format), path) != AI_SUCCESS) {
    throw Error(path + ": assimp could not write " + exportFormatName(format) + ": " +
                exporter.GetErrorString());
  }
}

/// The shapes of a moveit_msgs/CollisionObject: its primitives and meshes, each placed with the
/// object pose times its own pose, named "<id>" or "<id>/<k>".
static std::vector<Obstacle> objectShapes(const Field& object, const std::string& id,
                                          const std::string& yaml_path) {
  const Field object_pose = object.child("pose");
  const Eigen::Isometry3d world_T_object =
      object_pose.present() ? pose(object_pose) : Eigen::Isometry3d::Identity();
  std::vector<Obstacle> shapes;
  auto addShapes = [&](const char* list_key, const char* poses_key, bool is_mesh) {
    const Field list = object.child(list_key);
    const Field poses = object.child(poses_key);
    const size_t n = sequenceSize(list);
    const size_t np = sequenceSize(poses);
    if (poses.present() && np != n) {
      poses.fail("expected " + std::to_string(n) + " poses (one per entry of " + list_key +
                 "), got " + std::to_string(np));
    }
    for (size_t k = 0; k < n; ++k) {
      Obstacle o;
      o.shape = is_mesh ? meshShape(list.item(k), yaml_path + ": " + id) : primitive(list.item(k));
      o.base_T_shape =
          world_T_object * (poses.present() ? pose(poses.item(k)) : Eigen::Isometry3d::Identity());
      shapes.push_back(std::move(o));
    }
  };
  addShapes("primitives", "primitive_poses", false);
  addShapes("meshes", "mesh_poses", true);
  if (object.child("planes").present() && sequenceSize(object.child("planes")) > 0) {
    object.child("planes").fail("object '" + id +
                                "': planes (infinite half-spaces) cannot be imported");
  }
  if (shapes.empty()) object.fail("object '" + id + "' has no primitives or meshes");
  for (size_t k = 0; k < shapes.size(); ++k)
    shapes[k].name = shapes.size() == 1 ? id : id + "/" + std::to_string(k);
  return shapes;
}

ImportedScene readMoveItScene(const std::string& yaml_path, const std::string& base_frame) {
  const Field root{&yaml_path, "", loadYaml(yaml_path)};
  if (!root.node.IsMap())
    root.fail("expected a moveit_msgs/PlanningScene mapping, got " + describe(root.node));
  ImportedScene out;
  const Field name = root.child("name");
  if (name.present()) out.name = text(name);
  const Field world = root.child("world");
  if (world.present() && !world.node.IsMap())
    world.fail("expected a mapping, got " + describe(world.node));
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
    if (!acceptedFrame(frame, base_frame)) {
      frame_field.fail(
          "object '" + id + "' is in frame '" + frame + "'; expected 'world'" +
          (base_frame.empty() ? std::string() : " or the robot base frame '" + base_frame + "'") +
          " (there is no TF tree to resolve other frames)");
    }
    if (!frame.empty() && out.frame.empty()) out.frame = frame;

    const Field operation = object.child("operation");
    if (operation.present()) {
      const std::string op = lower(text(operation));
      if (op != "0" && op != "add" && op != "+" && op != "2" && op != "append") {
        operation.fail("object '" + id + "': only ADD (0) and APPEND (2) can be imported, got " +
                       describe(operation.node));
      }
    }

    for (Obstacle& o : objectShapes(object, id, yaml_path)) out.obstacles.push_back(std::move(o));
  }

  // Held bodies: robot_state/attached_collision_objects, each in its link's frame.
  const Field held = root.child("robot_state").child("attached_collision_objects");
  for (size_t i = 0; i < sequenceSize(held); ++i) {
    const Field a = held.item(i);
    if (!a.node.IsMap()) a.fail("expected an attached collision object, got " + describe(a.node));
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
    for (Obstacle& o : objectShapes(object, id, yaml_path)) {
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
      const Field row = values.item(a).child("enabled");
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

static Eigen::VectorXd poseGoalConfiguration(const RobotModel& robot,
                                             const Eigen::Isometry3d& tip_goal,
                                             const Eigen::VectorXd& seed, const std::string& source,
                                             int attempt);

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
    out.goal = poseGoalConfiguration(robot, *out.goal_pose, out.start, yaml_path, 0);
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

static Eigen::VectorXd poseGoalConfiguration(const RobotModel& robot,
                                             const Eigen::Isometry3d& tip_goal,
                                             const Eigen::VectorXd& seed, const std::string& source,
                                             int attempt) {
  Rng rng(deriveSeed(0x1c0ffee, {static_cast<uint64_t>(attempt)}));
  IkSettings s;
  s.restarts = 40;
  const IkResult ik =
      solveIk(robot, tip_goal, attempt == 0 ? seed : robot.randomConfiguration(rng), rng, s);
  if (ik.status != IkStatus::Solved) {
    throw Error(source + ": goal_constraints/0: no IK solution reaches the goal pose (best " +
                std::to_string(ik.position_error_m * 100) + " cm, " +
                std::to_string(ik.rotation_error_rad) + " rad off)");
  }
  return ik.q;
}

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
  ImportedScene imported = readMoveItScene(scene_yaml, base_frame);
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
  if (request->goal_pose) {
    // A pose goal: the first of a fixed sequence of IK solutions that is collision-free.
    for (int attempt = 1; attempt <= 20 && world->inCollision(request->goal); ++attempt) {
      try {
        request->goal = poseGoalConfiguration(robot, *request->goal_pose, request->start,
                                              request_yaml, attempt);
      } catch (const Error&) {
      }
    }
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
