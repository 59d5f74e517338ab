// Scene point clouds: area-weighted surface samples and simulated single-view depth cameras.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "fmp/core/geometry.h"

namespace fmp::generator {

/// The surface of every obstacle as one mesh in the base frame (primitives tessellated).
TriangleMesh obstaclesMesh(const std::vector<Obstacle>& obstacles, int segments = 24);

/// `count` points on the mesh surface, triangles chosen in proportion to their area, uniform
/// inside each triangle. Deterministic given the seed. Throws fmp::Error on an empty mesh.
std::vector<Eigen::Vector3f> sampleSurface(const TriangleMesh& mesh, int count, uint64_t seed);

/// A pinhole depth camera looking along its +z axis (x right, y down, as ROS optical frames).
struct DepthCamera {
  Eigen::Isometry3d base_T_camera{Eigen::Isometry3d::Identity()};
  int width{160};
  int height{120};
  double horizontal_fov_deg{87.0};  ///< RealSense D435 depth
  double max_range_m{3.0};
  double noise_std_m{0.0};  ///< Gaussian noise along each ray
};

/// A camera at `eye` looking at `target` with world z as "up".
Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

/// Casts one ray per pixel against the mesh and returns the first hits (base frame), then
/// subsamples (or repeats) them to exactly `count` points, deterministically given the seed.
/// Returns fewer only when nothing is hit (empty).
std::vector<Eigen::Vector3f> renderDepthPoints(const TriangleMesh& mesh, const DepthCamera& camera,
                                               int count, uint64_t seed);

}  // namespace fmp::generator
