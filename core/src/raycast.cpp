// RayCaster over btBvhTriangleMeshShape::performRaycast.
#include "fmp/core/raycast.h"

#include <BulletCollision/CollisionShapes/btBvhTriangleMeshShape.h>
#include <BulletCollision/CollisionShapes/btTriangleMesh.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>

#include "bullet_convert.h"
#include "fmp/core/error.h"

namespace fmp {

struct RayCaster::Impl {
  btTriangleMesh triangles{true, false};
  std::unique_ptr<btBvhTriangleMeshShape> shape;
};

namespace {

class FirstHit : public btTriangleRaycastCallback {
 public:
  FirstHit(const btVector3& from, const btVector3& to) : btTriangleRaycastCallback(from, to, 0) {}
  btScalar reportHit(const btVector3&, btScalar fraction, int, int) override {
    if (fraction < best) best = fraction;
    return fraction;  // keep looking for closer hits
  }
  btScalar best{2.0};
};

}  // namespace

RayCaster::RayCaster(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.faces.empty()) throw Error("ray caster: the mesh has no triangles");
  for (const Eigen::Vector3i& f : mesh.faces) {
    impl_->triangles.addTriangle(toBullet(mesh.vertices[static_cast<size_t>(f[0])]),
                                 toBullet(mesh.vertices[static_cast<size_t>(f[1])]),
                                 toBullet(mesh.vertices[static_cast<size_t>(f[2])]), false);
  }
  impl_->shape = std::make_unique<btBvhTriangleMeshShape>(&impl_->triangles, true, true);
}

RayCaster::~RayCaster() = default;

std::optional<double> RayCaster::cast(const Eigen::Vector3d& origin,
                                      const Eigen::Vector3d& direction, double max_range_m) const {
  const btVector3 from = toBullet(origin);
  const btVector3 to = toBullet(Eigen::Vector3d(origin + direction.normalized() * max_range_m));
  FirstHit hit(from, to);
  impl_->shape->performRaycast(&hit, from, to);
  if (hit.best > 1.0) return std::nullopt;
  return hit.best * max_range_m;
}

}  // namespace fmp
