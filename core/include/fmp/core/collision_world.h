// Bullet-backed collision world: robot vs scene and self, booleans, signed distances, batches.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <utility>
#include <vector>

#include "fmp/core/collision_checker.h"
#include "fmp/core/geometry.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/robot_model.h"

namespace fmp {

/// Signed distance between two convex obstacles (base frame), with Bullet's GJK/EPA; the
/// generator's placement test. Throws fmp::Error for meshes (concave).
double obstacleDistance(const Obstacle& a, const Obstacle& b);

/// The pairs a Bullet query is limited to (`CollisionWorld::inCollisionAmong`): what a
/// conservative screen could not clear at one configuration. Bodies are link indices
/// (`Link::body`, as `RobotModel::bodies()` lists them); obstacles are the world's indices.
struct CollisionFocus {
  /// (body, obstacle) pairs, tested in this order (likeliest contact first pays off: the query
  /// stops at the first contact).
  std::vector<std::pair<int, int>> scene_pairs;
  /// (body, body) pairs, tested in this order; a pair the world does not check (one body,
  /// adjacent or disabled bodies) is skipped.
  std::vector<std::pair<int, int>> self_pairs;

  void clear() {
    scene_pairs.clear();
    self_pairs.clear();
  }
  size_t size() const { return scene_pairs.size() + self_pairs.size(); }
};

/// Robot against scene obstacles with Bullet shapes: primitives stay primitives (box, cylinder,
/// sphere, capsule), concave meshes become BVH triangle meshes, robot link meshes become convex
/// hulls. Every shape has margin 0 (exact geometry). Narrow phase is Bullet's GJK/EPA per pair
/// after an AABB prefilter. Not thread-safe; give each worker its own `clone()` (shapes are
/// shared read-only, so cloning is cheap).
class CollisionWorld : public CollisionChecker {
 public:
  /// The model must outlive the world.
  explicit CollisionWorld(const RobotModel& robot);
  ~CollisionWorld() override;
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /// A world with the same robot and obstacles and its own query state.
  std::unique_ptr<CollisionWorld> clone() const;
  std::unique_ptr<CollisionChecker> cloneChecker() const override { return clone(); }
  CheckerKind kind() const override { return CheckerKind::Bullet; }

  const RobotModel& robot() const override;
  /// Adds an obstacle (base frame) and returns its index. Throws fmp::Error on a degenerate
  /// shape (non-positive size, empty mesh) naming the obstacle.
  /// Returns the obstacle's index; a held body (`Obstacle::attached()`) becomes geometry of its
  /// link instead (it meets the scene and every other robot body but its touch links; a contact
  /// with the robot counts as self collision) and -1 is returned. Throws fmp::Error naming an
  /// unknown link.
  int addObstacle(const Obstacle& obstacle);
  void setObstacles(const std::vector<Obstacle>& obstacles) override;
  void clearObstacles();
  int obstacleCount() const;  ///< fixed obstacles (held bodies not counted)
  int attachedCount() const;  ///< held bodies
  const Obstacle& obstacle(int index) const;

  /// True when the robot at q touches an obstacle or itself (distance <= 0).
  bool inCollision(const Eigen::VectorXd& q) override;
  bool inSceneCollision(const Eigen::VectorXd& q);
  bool inSelfCollision(const Eigen::VectorXd& q) override;

  /// The verdict of `checkBatch({q}, {clearance_m})` restricted to the focus's pairs: true when
  /// a listed (body, obstacle) pair is in contact (with `clearance_m` > 0: nearer than it, as
  /// `sceneDistance` measures) or a listed self pair is in contact. Each pair is computed exactly
  /// as the whole-robot queries compute it, so the verdict equals theirs whenever every pair left
  /// out is clear. Only the named bodies' pieces are posed and tested. Throws fmp::Error when the
  /// world holds bodies (`attachedCount() > 0`: a focus does not name them) or an index is out
  /// of range.
  bool inCollisionAmong(const Eigen::VectorXd& q, const CollisionFocus& focus,
                        double clearance_m = 0.0);
  /// The same at link poses already computed for the configuration (`poses` of this world's
  /// robot, e.g. the sphere checker's for the q it just screened): no second forward kinematics.
  /// `kinematics()` becomes `poses`.
  bool inCollisionAmong(const KinematicsData& poses, const CollisionFocus& focus,
                        double clearance_m = 0.0);
  /// Pairs of focused queries settled without GJK: the separating axis GJK last found for the
  /// pair (kept in the frame of the pair's first body) still parts them, proven by the two
  /// support points along it. Consecutive confirmations are near each other, so it often does.
  int64_t pairsSettledByAxis() const;

  /// Minimum signed distance robot–scene; exact up to `threshold_m`.
  SignedDistance sceneDistance(const Eigen::VectorXd& q, double threshold_m) override;
  /// Minimum signed distance between enabled self pairs; exact up to `threshold_m`.
  SignedDistance selfDistance(const Eigen::VectorXd& q, double threshold_m);
  /// For every robot body with something closer than `threshold_m`: its nearest scene pair
  /// (and, with `include_self`, its nearest self pair), with witness points and normals.
  std::vector<Proximity> linkProximities(const Eigen::VectorXd& q, double threshold_m,
                                         bool include_self = false);
  /// Every (body, obstacle) pair and every enabled (body, body) self pair nearer than
  /// `threshold_m`, each with its closest witness pair (self pairs once, `link` < `other_link`).
  /// The optimiser constrains these pairs one by one, which is smoother than the per-body minimum.
  std::vector<Proximity> nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                   bool include_self = true) override;
  /// Self pairs in contact at q, as (body, body) link indices; `include_disabled` also tests the
  /// disabled non-adjacent pairs (what the self-collision sampling pass needs).
  std::vector<std::pair<int, int>> selfCollidingPairs(const Eigen::VectorXd& q,
                                                      bool include_disabled);

  /// True when every configuration on the straight joint-space segment a -> b (steps of at most
  /// `resolution_rad` per joint, b included, a assumed checked) is free of scene and self
  /// collision. Checks coarse to fine, so a colliding segment is usually rejected early.
  bool segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                   double resolution_rad) override;

  /// Checks configurations in order; see BatchOptions.
  BatchResult checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                         const BatchOptions& options = {}) override;

  /// Link poses of the last query.
  const KinematicsData& kinematics() const override;

 private:
  struct Impl;
  explicit CollisionWorld(std::unique_ptr<Impl> impl);
  /// `inCollisionAmong` once the links are posed.
  bool focusedQuery(const CollisionFocus& focus, double clearance_m);
  std::unique_ptr<Impl> impl_;
};

}  // namespace fmp
