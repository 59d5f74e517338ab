// PointNet++ grouping indices (farthest point sampling, ball query) and the robot point cloud,
// in plain C++: index computation needs no gradients, so it stays out of Torch.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "fmp/core/robot_model.h"
#include "fmp/policy/train.h"

namespace fmp::policy {

/// `count` indices of `points` (n x 3, row-major) chosen by farthest point sampling, starting
/// at index 0 (deterministic). count <= n.
std::vector<int64_t> farthestPointSample(const float* points, int n, int count);

/// For every centre, `k` indices of points within `radius` (the first found in index order,
/// padded by repeating the first hit; a centre with no point in range gets its nearest point).
/// Returns centres x k, row-major.
std::vector<int64_t> ballQuery(const float* points, int n, const float* centres, int m,
                               float radius, int k);

/// Exactly `count` points from `points`: an evenly strided subset when there are more (keeps
/// coverage for random and raster orders alike), cycled when there are fewer.
/// Throws fmp::Error when `points` is empty.
std::vector<float> resamplePoints(const std::vector<Eigen::Vector3f>& points, int count);

/// Grouping of one cloud for two set-abstraction layers.
struct Grouping {
  std::vector<int64_t> sa1_centres;  ///< K1 indices into the points
  std::vector<int64_t> sa1_groups;   ///< K1 x k1 indices into the points
  std::vector<int64_t> sa2_centres;  ///< K2 indices into the SA1 centres
  std::vector<int64_t> sa2_groups;   ///< K2 x k2 indices into the SA1 centres
};

/// Grouping of a scene cloud (`config.scene_points` points, n x 3 row-major).
Grouping sceneGrouping(const std::vector<float>& points, const ModelConfig& config);

/// The robot cloud P_r: points pre-sampled on each body's collision surface (in the body's
/// frame), moved by forward kinematics. Grouping is computed per body in its own frame, so it
/// is the same at every configuration (a body moves rigidly) and is computed once.
class RobotCloud {
 public:
  RobotCloud(const RobotModel& robot, const ModelConfig& config, uint64_t seed = 7);
  /// Writes config.robot_points x 3 floats (base frame) at configuration q.
  void pointsAt(const Eigen::VectorXd& q, float* out) const;
  const Grouping& grouping() const { return grouping_; }
  int size() const { return static_cast<int>(local_.size()); }

 private:
  const RobotModel* robot_;
  std::vector<Eigen::Vector3f> local_;  ///< point in its body's frame
  std::vector<int> link_;               ///< body link index per point
  Grouping grouping_;
};

}  // namespace fmp::policy
