// The fast collision tier: the robot's sphere model against analytic obstacles, many configurations
// per call.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "fmp/core/collision_checker.h"
#include "fmp/core/collision_world.h"

namespace fmp {

/// Counters of one checker (cumulative since construction or `resetStats`).
struct SphereCheckerStats {
  int64_t configurations{0};  ///< configurations evaluated by the batched kernel
  int64_t batches{0};         ///< kernel calls
};

/// Conservative collision checking with the robot's sphere model (`robotSpheres`):
/// - scene: every sphere against every obstacle, analytically for boxes, cylinders, capsules and
///   spheres, and exactly (triangle distance through a per-obstacle AABB tree) for meshes;
/// - self: sphere pairs of the enabled body pairs (the robot config's disabled pairs are skipped);
/// - hierarchy: a bounding sphere per body is tested against an obstacle (or the other body)
///   before its spheres; obstacles out of the robot's reach are dropped when the scene is set.
///
/// Boolean queries run a float kernel over blocks of 16 configurations (structure of arrays,
/// compiled for AVX-512, AVX2 and baseline x86-64 and picked at run time) with an early exit; the
/// one-configuration path runs the same kernel with one lane, so both give the same answers bit
/// for bit. Every radius is padded by `kFloatPad_m` to absorb float rounding, which keeps the
/// model conservative: a configuration it calls free is free for the exact geometry.
/// Distances (`sceneDistance`, `nearPairs`) are computed in double without the pad; their
/// gradients (the witness normals) are analytic and C¹ away from box edges and medial axes.
///
/// Not thread-safe: one checker per worker (`cloneChecker()` shares the immutable model).
class SphereChecker : public CollisionChecker {
 public:
  /// Radius padding (m) of the float kernel.
  static constexpr double kFloatPad_m = 1e-5;
  /// Lanes of the batched kernel.
  static constexpr int kLanes = 16;

  /// Uses `robotSpheres(robot)`. The model must outlive the checker.
  explicit SphereChecker(const RobotModel& robot);
  /// Uses the given spheres (tests, `fmp robot spheres`).
  SphereChecker(const RobotModel& robot, const std::vector<CollisionSphere>& spheres);
  ~SphereChecker() override;
  SphereChecker(SphereChecker&&) noexcept;
  SphereChecker& operator=(SphereChecker&&) noexcept;
  SphereChecker(const SphereChecker&) = delete;
  SphereChecker& operator=(const SphereChecker&) = delete;

  CheckerKind kind() const override { return CheckerKind::Spheres; }
  std::unique_ptr<CollisionChecker> cloneChecker() const override { return clone(); }
  /// A checker with the same model and scene and its own query state.
  std::unique_ptr<SphereChecker> clone() const;
  const RobotModel& robot() const override;
  /// Throws fmp::Error naming the obstacle for a degenerate shape (as CollisionWorld does).
  void setObstacles(const std::vector<Obstacle>& obstacles) override;
  int obstacleCount() const;
  /// Obstacles kept after the reach test (the rest cannot touch the robot at any configuration).
  int activeObstacleCount() const;
  const std::vector<CollisionSphere>& spheres() const;

  bool inCollision(const Eigen::VectorXd& q) override;
  bool inSelfCollision(const Eigen::VectorXd& q) override;
  SignedDistance sceneDistance(const Eigen::VectorXd& q, double threshold_m) override;
  std::vector<Proximity> nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                   bool include_self = true) override;
  const KinematicsData& kinematics() const override;
  bool segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                   double resolution_rad) override;
  BatchResult checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                         const BatchOptions& options = {}) override;

  /// The kernel on its own: flags[i] = 1 when configuration i (column i of `qs`, dof x n) is in
  /// collision (or within `clearance_m` of the scene, when > 0). `lanes` is kLanes (batched) or
  /// 1 (scalar path); with `stop_at_first` it returns after the first block holding a flag, and
  /// the unvisited flags stay 0. Returns how many configurations were evaluated.
  int flagConfigurations(const Eigen::MatrixXd& qs, std::vector<char>& flags, double clearance_m,
                         bool include_self, bool stop_at_first, int lanes = kLanes);

  /// Margin (m) of every test in `focusAt`, ten times the kernel's radius pad: a pair the float
  /// kernel can flag is never left out.
  static constexpr double kFocusPad_m = 1e-4;

  /// The pairs the model cannot clear at q, in double precision (for a configuration the kernel
  /// flagged): with `scene`, every (body, obstacle) pair where a sphere of the body comes nearer
  /// than `clearance_m` + kFocusPad_m to the obstacle; with `self`, every enabled body pair
  /// whose spheres come within kFocusPad_m of each other. Deepest first within each list.
  /// Obstacles are indices in the list given to `setObstacles` (those out of reach never
  /// appear). A body with collision geometry but no spheres is named with every obstacle and
  /// every enabled partner: the model cannot speak for it. The spheres contain the exact
  /// geometry, so every pair in contact (or nearer than `clearance_m`) there is named. Sets
  /// `kinematics()` to q.
  void focusAt(const Eigen::VectorXd& q, double clearance_m, bool scene, bool self,
               CollisionFocus& focus);

  const SphereCheckerStats& stats() const;
  void resetStats();

  struct Model;  ///< immutable robot data shared by clones (defined in the .cpp)

 private:
  struct Impl;
  explicit SphereChecker(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Counters of a `ScreenedChecker`.
struct ScreenStats {
  int64_t configurations{0};  ///< configurations answered
  int64_t flagged{0};         ///< the sphere model flagged them, so Bullet was asked
  int64_t cleared{0};         ///< of those, Bullet found free (the model's false collisions)
  /// (body, obstacle) and (body, body) pairs Bullet was asked about for the flagged ones (only
  /// those the spheres could not clear, never the whole robot)
  int64_t pairs_to_bullet{0};
  int64_t distance_queries_to_bullet{
      0};  ///< distance queries with something near (Bullet answered)
  /// Convex piece pairs of those that a cached separating axis settled without GJK
  /// (`CollisionWorld::pairsSettledByAxis`).
  int64_t pairs_settled_by_axis{0};
};

/// The checker behind `--checker spheres`: the sphere model answers every query it can answer
/// "free" (booleans) or "nothing within the threshold" (distances); everything else is asked of
/// Bullet. A flagged boolean query asks Bullet only about the (body, obstacle) and self pairs
/// the spheres could not clear (`SphereChecker::focusAt`, `CollisionWorld::inCollisionAmong`). The
/// model is conservative, so every answer is exactly Bullet's, at the sphere model's cost wherever
/// the robot is clear of obstacles (most of a planner's checks). The sphere model's own distances
/// (lower bounds of Bullet's) stay available through `spheres()`. A scene with held bodies
/// (`Obstacle::attached()`) is answered by Bullet alone: the sphere model does not carry them yet.
class ScreenedChecker : public CollisionChecker {
 public:
  /// The model must outlive the checker.
  explicit ScreenedChecker(const RobotModel& robot);
  ScreenedChecker(std::unique_ptr<SphereChecker> spheres, std::unique_ptr<CollisionWorld> bullet);
  ~ScreenedChecker() override;
  ScreenedChecker(const ScreenedChecker&) = delete;
  ScreenedChecker& operator=(const ScreenedChecker&) = delete;

  CheckerKind kind() const override { return CheckerKind::Spheres; }
  std::unique_ptr<CollisionChecker> cloneChecker() const override;
  const RobotModel& robot() const override;
  void setObstacles(const std::vector<Obstacle>& obstacles) override;

  bool inCollision(const Eigen::VectorXd& q) override;
  bool inSelfCollision(const Eigen::VectorXd& q) override;
  SignedDistance sceneDistance(const Eigen::VectorXd& q, double threshold_m) override;
  std::vector<Proximity> nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                   bool include_self = true) override;
  const KinematicsData& kinematics() const override;
  bool segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                   double resolution_rad) override;
  BatchResult checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                         const BatchOptions& options = {}) override;

  SphereChecker& spheres() { return *spheres_; }
  /// False when the scene has held bodies: the sphere model does not cover them, so whoever
  /// reads `spheres()` directly must ask Bullet instead (this checker itself then does).
  bool spheresCoverScene() const { return !bullet_only_; }
  const ScreenStats& screenStats() const { return stats_; }

 private:
  /// Bullet's verdict on configurations the spheres flagged (counted), asked only about the pairs
  /// the spheres could not clear.
  bool confirm(const Eigen::VectorXd& q, const BatchOptions& options);

  /// Added to a distance threshold before the spheres decide that nothing is near.
  static constexpr double kDistanceSlack_m = 1e-5;

  std::unique_ptr<SphereChecker> spheres_;
  std::unique_ptr<CollisionWorld> bullet_;
  KinematicsData kin_;  ///< poses of the last distance query the spheres settled
  bool kin_from_bullet_{false};
  bool bullet_only_{false};  ///< the scene has held bodies, which the sphere model lacks
  ScreenStats stats_;
  CollisionFocus focus_;  ///< the pairs of the last confirmation (kept for its capacity)
};

}  // namespace fmp
