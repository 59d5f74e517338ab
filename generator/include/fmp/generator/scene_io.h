// Scene export (glTF / OBJ / PLY via assimp) and import of MoveIt planning scenes and meshes.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fmp/core/geometry.h"
#include "fmp/core/ik.h"
#include "fmp/core/robot_model.h"
#include "fmp/db/database.h"
#include "fmp/generator/scene_store.h"

namespace fmp::generator {

/// File formats `exportScene` writes.
enum class ExportFormat {
  Gltf,  ///< glTF 2.0 text (.gltf + .bin beside it); one node per part, points as POINTS
  Glb,   ///< glTF 2.0 binary (one .glb file); same content as Gltf
  Obj,   ///< Wavefront OBJ (+ .mtl beside it); one group per part, points as `p` elements
  Ply,   ///< PLY (ASCII); one merged vertex/face list, parts told apart by vertex colour
};

/// "gltf", "glb", "obj" or "ply" (case-insensitive). Throws fmp::Error listing the choices.
ExportFormat exportFormatFromName(const std::string& name);
/// The lower-case name of the format ("gltf", ...).
const char* exportFormatName(ExportFormat format);

/// Writes the scene for viewing, everything in the robot base frame (metres):
/// - node "scene": `scene.mesh`, or `obstaclesMesh(scene.obstacles)` when the mesh is empty;
/// - node "points": `scene.points` as a point primitive (skipped when `with_points` is false or
///   the scene has none);
/// - node "robot": when `robot` and `robot_q` are both given, the robot's collision geometry at
///   `robot_q` (each link's shapes tessellated and placed with base_T_link * link_T_shape).
/// Each part has its own material and vertex colour (grey scene, blue points, orange robot).
/// glTF is +Y up, so glTF/GLB files get a root node rotating the base frame's +Z up to +Y;
/// OBJ and PLY vertices are the base-frame coordinates as they are. PLY has no nodes: the parts
/// are one vertex list and points are single-index faces. Throws fmp::Error naming `path` when
/// the scene has no geometry, `robot_q` is invalid for the robot, or assimp cannot write.
void exportScene(const Scene& scene, const std::string& path, ExportFormat format,
                 const RobotModel* robot = nullptr, const Eigen::VectorXd* robot_q = nullptr,
                 bool with_points = true);

/// Obstacles read from a `moveit_msgs/PlanningScene` YAML document.
struct ImportedScene {
  std::string name;                 ///< top-level `name` ("" when absent)
  std::vector<Obstacle> obstacles;  ///< in the robot base frame, one per primitive / mesh
  std::string frame;                ///< the frame the objects were given in ("world" when none)
  /// `allowed_collision_matrix`: the name pairs whose contact is allowed (entry_values true),
  /// and the names allowed to touch anything (default_entry_values true). Names are robot links
  /// or object ids; `allowMoveItContacts` turns the robot–object ones into obstacle entries.
  std::vector<std::pair<std::string, std::string>> allowed_pairs;
  std::vector<std::string> allowed_everywhere;
  /// Field paths read but not imported ("foo", "world/collision_objects/0/bar", "link_padding"):
  /// keys no PlanningScene, World, RobotState, CollisionObject, AttachedCollisionObject, ACM,
  /// mesh or transform message has, and fields fmp cannot honour (non-zero link_padding,
  /// non-unit link_scale, object_colors, a non-empty world/octomap, multi_dof_joint_state joints
  /// away from the identity). `readMoveItScene` also names them in one warning line.
  std::vector<std::string> ignored_fields;
};

/// Applies a scene's allowed collision matrix for `robot`: each allowed (robot link, object id)
/// pair becomes the link in that object's obstacles' `allowed_links`; a name allowed to touch
/// anything allows all pairs it is in. Robot–robot pairs are left to the robot config (its
/// disabled pairs). Returns the names that are neither a link nor an object (ignored).
std::vector<std::string> allowMoveItContacts(ImportedScene& scene, const RobotModel& robot);

/// Reads `world/collision_objects` of a PlanningScene YAML file as MoveIt, its YAML tools and
/// robowflex (MotionBenchMaker) write it: keys in any order, flow or block style, points and
/// quaternions as maps or lists. Primitives follow shape_msgs/SolidPrimitive: BOX [x, y, z],
/// SPHERE [radius], CYLINDER [height, radius]; the type is a name (box, sphere, cylinder) or its
/// constant (1, 2, 3); cones are rejected. Meshes are shape_msgs/Mesh (vertices {x, y, z},
/// triangles {vertex_indices} or [i, j, k]) or a file: `resource` (package://NAME/..., file://
/// absolute path, or a path relative to the YAML file's folder) scaled by `dimensions`
/// [sx, sy, sz]; package://NAME is searched in `package_paths`, ROS_PACKAGE_PATH,
/// AMENT_PREFIX_PATH/share and the folders above the YAML file. A shape_msgs/Plane becomes a
/// 10 m x 10 m x 1 cm box whose top face is the plane (below it, against the normal), centred
/// at the plane's point nearest the origin. A shape's pose is the object `pose` (identity when
/// absent) times its `primitive_poses` / `mesh_poses` / `plane_poses` entry.
/// `header/frame_id` must be empty, "world", `base_frame` (when given), all taken to be the
/// robot base frame, or a frame `fixed_frame_transforms` connects to them (a transform between
/// world and the base frame must be the identity). `allowed_collision_matrix` rows are
/// `{enabled: [...]}` or plain lists of booleans. `is_diff`, `robot_model_name`,
/// `robot_state/joint_state`, subframes and object types are accepted and not used; see
/// `ImportedScene::ignored_fields` for what is named as ignored. An object with several shapes
/// gives obstacles named "<id>/<k>". Throws fmp::Error naming the file, line, field path and
/// value.
ImportedScene readMoveItScene(const std::string& yaml_path, const std::string& base_frame = "",
                              const std::vector<std::string>& package_paths = {});

/// Start and goal configurations (planning-chain order, rad / m) of a MotionPlanRequest.
struct ImportedRequest {
  Eigen::VectorXd start;
  Eigen::VectorXd
      goal;  ///< a joint goal; for a pose goal, an IK solution (prepared imports prefer a free one)
  /// A pose goal (position + orientation constraints): the tip pose it asks for, base frame.
  std::optional<Eigen::Isometry3d> goal_pose;
  /// A pose goal's IK solutions and the one `goal` is (the closest to the start; a prepared
  /// import chooses among them again with the scene's collision test, `rechooseIk`).
  std::optional<IkChoice> goal_ik;
};

/// Reads `start_state/joint_state` and the first `goal_constraints` entry: its joint constraints,
/// or a pose goal (one position constraint, whose region's first primitive pose is the target
/// of the link's `target_point_offset`, and one orientation constraint, on the same link rigidly
/// attached to the tip), solved by IK. Its joint constraints
/// of a `moveit_msgs/MotionPlanRequest` YAML file, matching joints by name to
/// `robot.chainJointNames()`. Joints of the URDF outside the chain are ignored. Throws
/// fmp::Error naming the file, field and joint for a missing chain joint, a name the robot does
/// not have, mismatched name/position lengths, or values outside the limits.
ImportedRequest readMoveItRequest(const std::string& yaml_path, const RobotModel& robot);

/// Where and how imported rows are stored.
struct ImportOptions {
  std::string family{"imported"};  ///< scenes.family / problems.family
  std::string split{"heldout"};    ///< train | val | heldout
  int points{4096};                ///< surface points sampled for the scene point cloud (>= 1)
  uint64_t seed{1};                ///< seed of the surface sampling
  /// Searched first for a scene mesh's package://NAME/... resource (see readMoveItScene).
  std::vector<std::string> package_paths;
};

/// Imports a PlanningScene YAML (and, when `request_yaml` is not empty, a MotionPlanRequest as
/// one problem for `robot`) in one transaction with a `runs` row of kind "import". Returns the
/// scene id. Nothing is written when anything fails (fmp::Error naming the file and field).
int64_t importMoveIt(db::Database& db, const std::string& scene_yaml,
                     const std::string& request_yaml, const RobotModel& robot,
                     const ImportOptions& options);

/// What `importMoveItSet` does with a problem whose start or goal is in collision.
enum class InvalidProblems { Keep, Skip };

struct MoveItSetOptions {
  ImportOptions import;      ///< family: used for a flat folder (default: the folder's name)
  bool family_given{false};  ///< true: `import.family` names every problem's family
  InvalidProblems invalid{InvalidProblems::Keep};
};

/// One scene/request pair of a MotionBenchMaker-layout folder.
struct MoveItPair {
  std::string family;
  std::string number;  ///< "0001" of scene0001.yaml / request0001.yaml
  std::string scene_yaml;
  std::string request_yaml;
};

/// The pairs of a problem set: DIR/<family>/sceneNNNN.yaml + requestNNNN.yaml (family from the
/// folder name), or the same files flat in DIR. Sorted by family, then number. Throws
/// fmp::Error naming the folder when it has no pairs, or naming a scene without its request.
std::vector<MoveItPair> findMoveItPairs(const std::string& dir, const std::string& flat_family);

struct MoveItSetReport {
  int pairs{0};     ///< found in the folder
  int imported{0};  ///< written by this call (valid and kept invalid ones)
  int already{0};   ///< imported by an earlier call (same scene and request bytes)
  int invalid{0};   ///< start or goal in collision (kept or skipped per the options)
  int invalid_skipped{0};
  int rejected{0};                    ///< unreadable: bad YAML, unknown joint, outside the limits
  std::vector<std::string> messages;  ///< one per invalid or rejected problem
  int64_t run_id{0};
  double seconds{0.0};
};

/// Imports a whole MoveIt problem set for `robot` (loaded once by the caller): one transaction
/// per problem, all under one `runs` row of kind "import"; a problem already imported (same
/// file hashes, same family) is skipped, so a killed import resumes. An invalid problem is
/// named with the colliding pair; a rejected one with file, line and field, and the set goes on.
/// `progress(done, total)` is called after every pair.
MoveItSetReport importMoveItSet(db::Database& db, const std::string& dir, const RobotModel& robot,
                                const MoveItSetOptions& options,
                                const std::function<void(int, int)>& progress = {});

/// The files `exportMoveIt` wrote.
struct ExportedMoveIt {
  std::string scene_yaml;    ///< DIR/sceneNNNN.yaml (NNNN: the problem id, at least 4 digits)
  std::string request_yaml;  ///< DIR/requestNNNN.yaml
};

/// Writes problem `problem_id` of `db` as a moveit_msgs/PlanningScene and a MotionPlanRequest
/// (joint goal) that MoveIt and `importMoveIt` read back to the same problem: obstacles as
/// SolidPrimitives (boxes, spheres, cylinders) or shape_msgs/Mesh (meshes; capsules tessellated),
/// in the robot base frame, numbers with 17 significant digits; a repeated obstacle name gets
/// "_<index>" (MoveIt ids are unique). A folder of exports is itself a
/// set for `importMoveItSet`. Throws fmp::Error naming the problem or the file.
ExportedMoveIt exportMoveIt(db::Database& db, int64_t problem_id, const RobotModel& robot,
                            const std::string& out_dir);

/// Imports a triangle mesh file (anything assimp reads) as one concave `Mesh` obstacle named
/// after the file: vertices scaled by `scale` (per axis) in the file's frame, then placed with
/// `base_T_mesh`. When `robot` is given its robots row is ensured and the scene metadata records
/// whether the robot's neutral configuration collides with the mesh. One transaction, one
/// `runs` row of kind "import"; returns the scene id.
int64_t importMesh(db::Database& db, const std::string& mesh_path,
                   const Eigen::Isometry3d& base_T_mesh, const Eigen::Vector3d& scale,
                   const RobotModel* robot, const ImportOptions& options);

}  // namespace fmp::generator
