// Ray casting against a triangle mesh (Bullet's BVH), for simulated depth cameras.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>

#include "fmp/core/geometry.h"

namespace fmp {

/// Builds a BVH over the mesh once; `cast` is const and thread-safe.
class RayCaster {
 public:
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// Distance along the unit direction to the first triangle hit within `max_range_m`.
  std::optional<double> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                             double max_range_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fmp
