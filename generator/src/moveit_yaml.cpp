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

Eigen::VectorXd scene_io_detail::poseGoalConfiguration(const RobotModel& robot,
                                                       const Eigen::Isometry3d& tip_goal,
                                                       const Eigen::VectorXd& seed,
                                                       const std::string& source, int attempt) {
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
