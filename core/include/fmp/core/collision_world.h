// Bullet-backed collision world: robot vs scene and self, booleans, signed distances, batches.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "fmp/core/geometry.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/robot_model.h"

namespace fmp {

/// The closest pair between one robot body and the other object (an obstacle or another body).
struct Proximity {
  int link{-1};        ///< robot body (link index)
  int obstacle{-1};    ///< obstacle index, -1 for a self pair
  int other_link{-1};  ///< the other body for self pairs, -1 otherwise
  double distance_m{0.0};  ///< signed: negative is penetration depth
  Eigen::Vector3d point_on_link_base{Eigen::Vector3d::Zero()};   ///< witness on the link
  Eigen::Vector3d point_on_other_base{Eigen::Vector3d::Zero()};  ///< witness on the other
  /// Unit normal pointing from the other object towards the link: moving the link's witness
  /// point along it increases the distance (the TrajOpt gradient direction).
  Eigen::Vector3d normal_base{Eigen::Vector3d::UnitZ()};
};

/// Result of a minimum-distance query with a threshold.
struct SignedDistance {
  /// Exact when below the threshold; equal to the threshold when `beyond_threshold`.
  double distance_m{0.0};
  bool beyond_threshold{true};  ///< nothing closer than the threshold
  Proximity nearest;            ///< valid when !beyond_threshold
};

/// What a batch query flags.
struct BatchOptions {
  /// 0: flag configurations in collision. > 0: flag those with scene clearance below it.
  double clearance_m{0.0};
  bool include_self{true};     ///< also flag self collision
  bool stop_at_first{true};    ///< early exit at the first flagged configuration
};

struct BatchResult {
  std::vector<char> flagged;  ///< one per configuration checked (size = checked)
  int first_flagged{-1};      ///< index of the first flagged configuration, -1 for none
  int flagged_count{0};
  int checked{0};             ///< configurations evaluated (fewer than given on early exit)
};

/// Signed distance between two convex obstacles (base frame), with Bullet's GJK/EPA; the
/// generator's placement test. Throws fmp::Error for meshes (concave).
double obstacleDistance(const Obstacle& a, const Obstacle& b);

/// Robot against scene obstacles with Bullet shapes: primitives stay primitives (box, cylinder,
/// sphere, capsule), concave meshes become BVH triangle meshes, robot link meshes become convex
/// hulls. Every shape has margin 0 (exact geometry). Narrow phase is Bullet's GJK/EPA per pair
/// after an AABB prefilter. Not thread-safe; give each worker its own `clone()` (shapes are
/// shared read-only, so cloning is cheap).
class CollisionWorld {
 public:
  /// The model must outlive the world.
  explicit CollisionWorld(const RobotModel& robot);
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /// A world with the same robot and obstacles and its own query state.
  std::unique_ptr<CollisionWorld> clone() const;

  const RobotModel& robot() const;
  /// Adds an obstacle (base frame) and returns its index. Throws fmp::Error on a degenerate
  /// shape (non-positive size, empty mesh) naming the obstacle.
  int addObstacle(const Obstacle& obstacle);
  void setObstacles(const std::vector<Obstacle>& obstacles);
  void clearObstacles();
  int obstacleCount() const;
  const Obstacle& obstacle(int index) const;

  /// True when the robot at q touches an obstacle or itself (distance <= 0).
  bool inCollision(const Eigen::VectorXd& q);
  bool inSceneCollision(const Eigen::VectorXd& q);
  bool inSelfCollision(const Eigen::VectorXd& q);

  /// Minimum signed distance robot–scene; exact up to `threshold_m`.
  SignedDistance sceneDistance(const Eigen::VectorXd& q, double threshold_m);
  /// Minimum signed distance between enabled self pairs; exact up to `threshold_m`.
  SignedDistance selfDistance(const Eigen::VectorXd& q, double threshold_m);
  /// For every robot body with something closer than `threshold_m`: its nearest scene pair
  /// (and, with `include_self`, its nearest self pair), with witness points and normals.
  std::vector<Proximity> linkProximities(const Eigen::VectorXd& q, double threshold_m,
                                         bool include_self = false);
  /// Every (body, obstacle) pair and every enabled (body, body) self pair nearer than
  /// `threshold_m`, each with its closest witness pair (self pairs once, `link` < `other_link`).
  /// The optimiser constrains these pairs one by one, which is smoother than the per-body minimum.
  std::vector<Proximity> nearPairs(const Eigen::VectorXd& q, double threshold_m, bool include_self = true);
  /// Self pairs in contact at q, as (body, body) link indices; `include_disabled` also tests the
  /// disabled non-adjacent pairs (what the self-collision sampling pass needs).
  std::vector<std::pair<int, int>> selfCollidingPairs(const Eigen::VectorXd& q,
                                                      bool include_disabled);

  /// True when every configuration on the straight joint-space segment a -> b (steps of at most
  /// `resolution_rad` per joint, b included, a assumed checked) is free of scene and self
  /// collision. Checks coarse to fine, so a colliding segment is usually rejected early.
  bool segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double resolution_rad);

  /// Checks configurations in order; see BatchOptions.
  BatchResult checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                         const BatchOptions& options = {});

  /// Link poses of the last query.
  const KinematicsData& kinematics() const;

 private:
  struct Impl;
  explicit CollisionWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace fmp
