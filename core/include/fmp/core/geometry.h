// Geometry value types shared by every stage: shapes, triangle meshes and posed obstacles.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace fmp {

/// An indexed triangle mesh; vertices in metres in the mesh's own frame.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;  ///< counter-clockwise seen from outside
};

/// Axis-aligned box centred on its frame; `size_m` holds the full edge lengths (x, y, z).
struct Box {
  Eigen::Vector3d size_m{Eigen::Vector3d::Zero()};
};
/// Cylinder along its frame's z axis, centred on the frame.
struct Cylinder {
  double radius_m{0.0};
  double length_m{0.0};
};
/// Sphere centred on its frame.
struct Sphere {
  double radius_m{0.0};
};
/// Capsule along z: a segment of `length_m` (between the two sphere centres) swept by a sphere.
struct Capsule {
  double radius_m{0.0};
  double length_m{0.0};
};
/// A triangle mesh. Robot links use its convex hull; scene obstacles use it as it is (concave).
struct Mesh {
  std::shared_ptr<const TriangleMesh> mesh;  ///< shared, immutable
  std::string source;                        ///< file it came from, for messages
};

using Shape = std::variant<Box, Cylinder, Sphere, Capsule, Mesh>;

/// "box", "cylinder", "sphere", "capsule" or "mesh".
const char* shapeKind(const Shape& shape);

/// A shape placed in a frame: `parent_T_shape` maps shape coordinates into the parent frame
/// (the robot base frame for obstacles, the link frame for robot geometry).
struct PlacedShape {
  Shape shape;
  Eigen::Isometry3d parent_T_shape{Eigen::Isometry3d::Identity()};
};

/// A scene obstacle in the robot base frame.
struct Obstacle {
  std::string name;
  Shape shape;
  Eigen::Isometry3d base_T_shape{Eigen::Isometry3d::Identity()};
  /// Robot links allowed to touch it (a MoveIt allowed collision matrix entry: a mount plate,
  /// a held object): Bullet skips those link–obstacle pairs; the sphere screen keeps them, so it
  /// stays conservative and asks Bullet.
  std::vector<std::string> allowed_links;
  /// Empty: fixed in the scene. Otherwise a body carried by this robot link (MoveIt's
  /// attached_collision_objects: a held object): `base_T_shape` is then its pose in the link's
  /// frame, `allowed_links` its touch links, and it collides with the scene and with the rest of
  /// the robot as robot geometry (a mesh as its hull).
  std::string attached_link;
  bool attached() const { return !attached_link.empty(); }
};

}  // namespace fmp
