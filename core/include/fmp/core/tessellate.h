// Triangle meshes of primitive shapes, for rendering, export and surface point sampling.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "fmp/core/geometry.h"

namespace fmp {

/// A closed, outward-facing triangle mesh of the shape in its own frame. Curved shapes use
/// `segments` around their axis (>= 3). Meshes are returned as they are.
TriangleMesh tessellate(const Shape& shape, int segments = 24);

/// `count` points on the mesh's triangles, area-weighted (each triangle picked by its share of
/// the area, then a uniform point in it), seeded; empty for a mesh without area.
std::vector<Eigen::Vector3d> sampleTriangles(const TriangleMesh& mesh, int count, uint64_t seed);

/// Appends `part` moved by `out_T_part` to `out`.
void appendTransformed(TriangleMesh& out, const TriangleMesh& part,
                       const Eigen::Isometry3d& out_T_part);

}  // namespace fmp
