// The hot-loop collision interface: Bullet (exact) and the sphere model (fast, conservative).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "fmp/core/geometry.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/robot_model.h"

namespace fmp {

/// The closest pair between one robot body and the other object (an obstacle or another body).
struct Proximity {
  int link{-1};            ///< robot body (link index)
  int obstacle{-1};        ///< obstacle index, -1 for a self pair
  int other_link{-1};      ///< the other body for self pairs, -1 otherwise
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
  bool include_self{true};   ///< also flag self collision
  bool stop_at_first{true};  ///< early exit at the first flagged configuration
};

struct BatchResult {
  std::vector<char> flagged;  ///< one per configuration checked (size = checked)
  int first_flagged{-1};      ///< index of the first flagged configuration, -1 for none
  int flagged_count{0};
  int checked{0};  ///< configurations evaluated (fewer than given on early exit)
};

/// Which checker serves the hot loops (planning, shortcutting, optimiser constraints, screens).
enum class CheckerKind { Bullet, Spheres };

/// "bullet" or "spheres".
const char* checkerKindName(CheckerKind kind);
/// Parses "bullet" / "spheres"; throws fmp::Error naming `what` and the value otherwise.
CheckerKind parseCheckerKind(const std::string& name, const std::string& what = "--checker");

/// What every hot loop needs from a collision checker. `CollisionWorld` (Bullet, exact) and
/// `SphereChecker` (sphere model, conservative: what it calls free is free) implement it. Not
/// thread-safe: give each worker its own `cloneChecker()`.
class CollisionChecker {
 public:
  virtual ~CollisionChecker() = default;

  virtual CheckerKind kind() const = 0;
  virtual std::unique_ptr<CollisionChecker> cloneChecker() const = 0;
  virtual const RobotModel& robot() const = 0;
  /// Replaces the scene (obstacles in the base frame).
  virtual void setObstacles(const std::vector<Obstacle>& obstacles) = 0;

  /// True when the robot at q touches an obstacle or itself.
  virtual bool inCollision(const Eigen::VectorXd& q) = 0;
  virtual bool inSelfCollision(const Eigen::VectorXd& q) = 0;
  /// Minimum signed distance robot–scene, exact (for the checker's geometry) up to `threshold_m`.
  virtual SignedDistance sceneDistance(const Eigen::VectorXd& q, double threshold_m) = 0;
  /// Every (body, obstacle) pair and every enabled (body, body) self pair nearer than
  /// `threshold_m`, each with its closest witness pair (self pairs once, `link` < `other_link`).
  virtual std::vector<Proximity> nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                           bool include_self = true) = 0;
  /// Link poses of the last distance query (what `nearPairs` witnesses refer to).
  virtual const KinematicsData& kinematics() const = 0;
  /// True when every configuration a + (b − a)·i/n, i = 1..n, n = ceil(max_j |b_j − a_j| /
  /// resolution_rad), is free (a is assumed checked). Coarse to fine, early exit.
  virtual bool segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                           double resolution_rad) = 0;
  /// Checks configurations in order; see BatchOptions.
  virtual BatchResult checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                                 const BatchOptions& options = {}) = 0;
};

/// A checker of the given kind for the robot (the model must outlive it): Bullet's
/// `CollisionWorld`, or for spheres the `ScreenedChecker` (sphere model first, Bullet confirms
/// what it flags; booleans equal Bullet's).
std::unique_ptr<CollisionChecker> makeChecker(CheckerKind kind, const RobotModel& robot);

/// Steps of the segment a -> b at `resolution_rad`: n = ceil(max_j |b_j − a_j| / resolution_rad),
/// at least 1. Configuration i (1..n) is `segmentPoint(a, b, i, n)`.
int segmentSteps(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double resolution_rad);
/// a + (b − a)·i/n, exactly b for i = n.
Eigen::VectorXd segmentPoint(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int i, int n);

/// The order in which `segmentFree` visits the n interior-and-end indices 1..n: n first, then
/// coarse to fine (midpoints of ever smaller strides), so a colliding segment fails early.
std::vector<int> coarseToFineOrder(int n);

}  // namespace fmp
