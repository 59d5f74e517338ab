// Eigen <-> Bullet conversions, in one place (private to core/src).
#pragma once

#include <LinearMath/btTransform.h>

#include <Eigen/Geometry>

namespace fmp {

inline btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

inline btTransform toBullet(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d& r = t.linear();
  btMatrix3x3 basis(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1),
                    r(2, 2));
  return btTransform(basis, toBullet(Eigen::Vector3d(t.translation())));
}

}  // namespace fmp
