// Immutable robot description loaded from URDF: links, joints, limits, collision geometry.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fmp/core/convex_decomposition.h"
#include "fmp/core/geometry.h"

namespace fmp {

/// How far (rad, or m for prismatic joints) a configuration may pass a joint limit and still be
/// within it: rounding of interpolated and integrated paths, far below any real violation.
constexpr double kJointLimitTolerance = 1e-6;

enum class JointType { Revolute, Continuous, Prismatic, Fixed };

/// "revolute", "continuous", "prismatic" or "fixed".
const char* jointTypeName(JointType type);

/// One URDF joint. Joint values are radians (revolute, continuous) or metres (prismatic).
struct Joint {
  std::string name;
  JointType type{JointType::Fixed};
  int parent_link{-1};
  int child_link{-1};
  Eigen::Isometry3d parent_T_joint{Eigen::Isometry3d::Identity()};  ///< joint frame at value 0
  Eigen::Vector3d axis{Eigen::Vector3d::UnitZ()};                   ///< unit, joint frame
  double lower{-std::numeric_limits<double>::infinity()};
  double upper{std::numeric_limits<double>::infinity()};
  double max_velocity{0.0};  ///< rad/s or m/s; 0 when the URDF gives none
  int chain_index{-1};       ///< position in the planning configuration q, -1 when not planned
  double held_value{0.0};    ///< value used when the joint is outside the chain
  int mimic_of{-1};          ///< joint index this joint mimics, -1 for none
  double mimic_multiplier{1.0};
  double mimic_offset{0.0};

  bool movable() const { return type != JointType::Fixed; }
};

/// One URDF link. Links joined by fixed joints move as one rigid *body*; `body` names the link
/// whose frame that body uses (the nearest ancestor reached through a movable joint, or the root).
struct Link {
  std::string name;
  int parent_joint{-1};  ///< -1 for the root link
  int body{-1};
  std::vector<PlacedShape> collision;  ///< in this link's frame
};

/// A pair of bodies the self-collision check skips, and why ("adjacent", "default", "always",
/// "never" — the categories of MoveIt's setup assistant).
struct DisabledPair {
  std::string link_a;
  std::string link_b;
  std::string reason;
};

/// One sphere of the robot's conservative sphere model, rigidly attached to a body.
struct CollisionSphere {
  int body{-1};  ///< link index of the body (a `bodies()` entry)
  Eigen::Vector3d center_body{Eigen::Vector3d::Zero()};  ///< metres, in the body's frame
  double radius_m{0.0};
};

/// Where a URDF mesh URI points, as the loader resolves it: `package://NAME/rest` searched in
/// `package_paths` then the URDF's directory and its parent, `file://` and relative paths against
/// `urdf_dir`. Empty when a package file is not found.
std::string resolveMeshUri(const std::string& uri, const std::string& urdf_dir,
                           const std::vector<std::string>& package_paths);

/// How to turn a URDF into a planning model.
struct RobotLoadOptions {
  /// Directories searched for `package://NAME/rest`: DIR/NAME/rest, and DIR/rest when DIR's own
  /// name is NAME. The URDF's directory and its parent are always searched last.
  std::vector<std::string> package_paths;
  std::string base_link;  ///< planning chain start; empty = the URDF root link
  std::string tip_link;   ///< end effector; empty = the end of the longest chain of movable joints
  std::map<std::string, double> held_joint_values;  ///< joints outside the chain; default 0
  /// Robot config JSON with the disabled self-collision pairs. Empty: `<urdf stem>.fmp.json`
  /// beside the URDF if it exists; otherwise only adjacent pairs are disabled until
  /// `computeDisabledPairs` is run.
  std::string config_path;
  /// The robot config JSON itself (what a robots row stores); used instead of `config_path`
  /// when not empty.
  std::string config_text;
  /// Robot link meshes: convex pieces where a mesh is concave (a gripper's fingers), or the
  /// hull of each mesh (the collision model fmp used before pieces).
  LinkMeshMode link_meshes{LinkMeshMode::Pieces};
  ConvexDecompositionSettings decomposition;
};

/// What became of one robot link mesh (`RobotModel::linkMeshes`).
struct LinkMeshInfo {
  std::string link;
  std::string file;
  int pieces{1};           ///< convex shapes it collides as
  bool decomposed{false};  ///< false: its hull
  double mesh_volume_m3{0.0};
  double hull_volume_m3{0.0};
  int triangles{0};   ///< of the mesh file (coincident vertices merged when decomposed)
  double gap_m{0.0};  ///< deepest gap its hull closes (0: not measured, nearly convex)
};

/// Immutable robot model: topologically ordered links and joints, the planning chain, limits and
/// collision geometry. Per-query state lives in `KinematicsData`, so one model serves all threads.
class RobotModel {
 public:
  /// Loads a URDF file. Throws fmp::Error naming the file and element on malformed XML,
  /// unsupported joints, closed loops, missing meshes, unknown base/tip links.
  static RobotModel fromUrdfFile(const std::string& path, const RobotLoadOptions& options = {});
  /// Parses URDF text; `source` names it in messages and relative mesh URIs resolve against
  /// `base_dir`.
  static RobotModel fromUrdfString(const std::string& xml, const std::string& source,
                                   const std::string& base_dir,
                                   const RobotLoadOptions& options = {});

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }           ///< URDF path (or given name)
  const std::string& configPath() const { return config_path_; }  ///< "" when none was read
  const std::string& urdfText() const { return urdf_text_; }
  LinkMeshMode linkMeshMode() const { return link_mesh_mode_; }
  /// Every link mesh and how it collides (empty for a robot of primitives).
  const std::vector<LinkMeshInfo>& linkMeshes() const { return link_meshes_; }

  const std::vector<Link>& links() const { return links_; }     ///< parents before children
  const std::vector<Joint>& joints() const { return joints_; }  ///< parents before children
  int linkIndex(const std::string& name) const;   ///< throws fmp::Error naming the link
  int findLink(const std::string& name) const;    ///< -1 when absent
  int jointIndex(const std::string& name) const;  ///< throws fmp::Error naming the joint

  int dof() const { return static_cast<int>(chain_.size()); }
  const std::vector<int>& chainJoints() const { return chain_; }  ///< joint index per q entry
  std::vector<std::string> chainJointNames() const;
  const Eigen::VectorXd& lowerLimits() const { return lower_; }
  const Eigen::VectorXd& upperLimits() const { return upper_; }
  /// The first joint of q that is not finite or lies outside [lower, upper] by more than
  /// `tolerance`, or -1: the one limit test of the expert's verifier, best-of-N and the metrics.
  int jointOutsideLimits(const Eigen::VectorXd& q, double tolerance = kJointLimitTolerance) const;
  int baseLink() const { return base_link_; }
  int tipLink() const { return tip_link_; }

  /// Link indices that are bodies (own frame after folding fixed joints), parents first.
  const std::vector<int>& bodies() const { return bodies_; }
  /// Movable joints on the path root -> link, root first (what moves the link).
  const std::vector<int>& ancestorJoints(int link) const { return ancestors_[link]; }
  /// True when the two bodies are joined by one movable joint (directly or through bodies
  /// without geometry).
  bool adjacent(int body_a, int body_b) const;

  /// Values of the movable joints outside the chain that are not mimics (what --hold sets).
  std::map<std::string, double> heldJointValues() const;

  const std::vector<DisabledPair>& disabledPairs() const { return disabled_pairs_; }
  /// True when self-collision between the two bodies is skipped.
  bool collisionDisabled(int body_a, int body_b) const;
  /// Replaces the disabled pairs (link names must exist; adjacent pairs are always added).
  void setDisabledPairs(const std::vector<DisabledPair>& pairs);
  /// The fitted sphere model (`fmp robot spheres --write`), empty when the config has none.
  const std::vector<CollisionSphere>& collisionSpheres() const { return spheres_; }
  /// How the spheres were fitted (settings, per-body report), stored beside them.
  const std::string& sphereFitJson() const { return sphere_fit_json_; }
  /// Replaces the sphere model. Throws fmp::Error naming the body and value for a sphere on a
  /// link that is not a body, or a radius that is not finite and > 0.
  void setCollisionSpheres(const std::vector<CollisionSphere>& spheres,
                           const std::string& fit_json = "{}");
  /// Named configurations (an SRDF's group states: `ready`, `home`, ...), planning-chain order.
  const std::map<std::string, Eigen::VectorXd>& namedStates() const { return named_states_; }
  /// Replaces the named states. Throws fmp::Error naming the state and joint for a wrong size or
  /// a value outside the limits (`checkConfiguration`).
  void setNamedStates(const std::map<std::string, Eigen::VectorXd>& states);
  /// Writes the robot config JSON (base, tip, held joints, disabled pairs, spheres, named states)
  /// to `path`.
  void saveConfig(const std::string& path, const std::string& provenance_json = "{}") const;

  /// Throws fmp::Error naming the URDF and joint when q has the wrong size, is not finite, or
  /// lies outside the limits by more than `tolerance`.
  void checkConfiguration(const Eigen::VectorXd& q, double tolerance = kJointLimitTolerance) const;
  /// The named state `ready`, else `home`, else all zeros moved into the limits where zero is
  /// outside them.
  Eigen::VectorXd neutralConfiguration() const;
  /// Uniform sample within the limits (continuous joints in [-pi, pi]).
  template <class Rng>
  Eigen::VectorXd randomConfiguration(Rng& rng) const;

 private:
  struct Loader;  ///< the steps of fromUrdfString (robot_model.cpp)

  void loadConfig(const std::string& path);
  void loadConfigText(const std::string& text, const std::string& where);
  void addAdjacentPairs();

  std::string name_;
  std::string source_;
  std::string config_path_;
  std::string urdf_text_;
  LinkMeshMode link_mesh_mode_{LinkMeshMode::Pieces};
  std::vector<LinkMeshInfo> link_meshes_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<int> chain_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  int base_link_{0};
  int tip_link_{0};
  std::vector<int> bodies_;
  std::vector<std::vector<int>> ancestors_;
  std::vector<DisabledPair> disabled_pairs_;
  std::vector<std::vector<char>> disabled_matrix_;  ///< by link index, symmetric
  std::vector<CollisionSphere> spheres_;
  std::string sphere_fit_json_{"{}"};
  std::map<std::string, Eigen::VectorXd> named_states_;
};

template <class Rng>
Eigen::VectorXd RobotModel::randomConfiguration(Rng& rng) const {
  Eigen::VectorXd q(dof());
  for (int i = 0; i < dof(); ++i) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1)
    q[i] = lower_[i] + u * (upper_[i] - lower_[i]);
  }
  return q;
}

}  // namespace fmp
