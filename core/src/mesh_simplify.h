// CGAL's edge-collapse simplification and point-to-surface distances for the convex
// decomposition (kept out of convex_decomposition.cpp so CGAL's headers compile once).
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "fmp/core/geometry.h"

namespace fmp::internal {

/// The closed mesh edge-collapsed (CGAL, Lindstrom-Turk cost and placement) to at most
/// `max_faces` triangles; nullopt when CGAL cannot read it as a closed, oriented 2-manifold.
std::optional<TriangleMesh> simplifyClosedMesh(const TriangleMesh& mesh, size_t max_faces);

/// Unsigned distances (m) from points to a triangle mesh's surface (CGAL AABB tree).
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const TriangleMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;

  double distance(const Eigen::Vector3d& p) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

}  // namespace fmp::internal
