// Surface sampling and ray-cast depth views of scene meshes.
#include "fmp/generator/point_cloud.h"

#include <algorithm>
#include <cmath>

#include "fmp/core/error.h"
#include "fmp/core/raycast.h"
#include "fmp/core/rng.h"
#include "fmp/core/tessellate.h"

namespace fmp::generator {

TriangleMesh obstaclesMesh(const std::vector<Obstacle>& obstacles, int segments) {
  TriangleMesh out;
  for (const Obstacle& o : obstacles) {
    if (!o.attached())
      appendTransformed(out, tessellate(o.shape, segments),
                        o.base_T_shape);  // held bodies move with the robot
  }
  return out;
}

std::vector<Eigen::Vector3f> sampleSurface(const TriangleMesh& mesh, int count, uint64_t seed) {
  if (mesh.faces.empty()) throw Error("point cloud: the scene mesh has no triangles");
  // At least one sample, so a mesh without area is refused whatever the count.
  const std::vector<Eigen::Vector3d> samples = sampleTriangles(mesh, std::max(count, 1), seed);
  if (samples.empty()) throw Error("point cloud: the scene mesh has zero area");
  std::vector<Eigen::Vector3f> points;
  points.reserve(static_cast<size_t>(std::max(count, 0)));
  for (int i = 0; i < count; ++i) points.push_back(samples[static_cast<size_t>(i)].cast<float>());
  return points;
}

Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}

std::vector<Eigen::Vector3f> renderDepthPoints(const TriangleMesh& mesh, const DepthCamera& camera,
                                               int count, uint64_t seed) {
  if (camera.width < 1 || camera.height < 1)
    throw Error("depth camera: width and height must be >= 1");
  const RayCaster caster(mesh);
  const double fx = (camera.width / 2.0) / std::tan(camera.horizontal_fov_deg * M_PI / 360.0);
  Rng rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Eigen::Vector3f> hits;
  const Eigen::Vector3d eye = camera.base_T_camera.translation();
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray_cam((u + 0.5 - camera.width / 2.0) / fx,
                                    (v + 0.5 - camera.height / 2.0) / fx, 1.0);
      const Eigen::Vector3d dir = (camera.base_T_camera.linear() * ray_cam).normalized();
      const std::optional<double> d = caster.cast(eye, dir, camera.max_range_m);
      if (!d) continue;
      const double range = *d + (camera.noise_std_m > 0 ? camera.noise_std_m * noise(rng) : 0.0);
      hits.push_back((eye + dir * range).cast<float>());
    }
  }
  if (hits.empty() || count <= 0) return {};
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) out.push_back(hits[static_cast<size_t>(rng() % hits.size())]);
  return out;
}

}  // namespace fmp::generator
