// Triangle mesh file I/O through assimp (STL, OBJ, DAE, glTF, PLY, ...).
#pragma once

#include <Eigen/Core>
#include <string>

#include "fmp/core/geometry.h"

namespace fmp {

/// Loads every mesh in the file, node transforms applied, triangulated, vertices scaled by
/// `scale` (per axis). Throws fmp::Error naming the file when assimp cannot read it or it
/// holds no triangles.
TriangleMesh loadMesh(const std::string& path,
                      const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// Writes the mesh with assimp. `format` is an assimp exporter id: "stl", "stlb", "obj",
/// "collada", "gltf2", "glb2", "ply", ... Throws fmp::Error when the export fails.
void saveMesh(const TriangleMesh& mesh, const std::string& path, const std::string& format);

/// Surface area (m²) and the enclosed volume (m³, positive for outward-facing triangles).
double surfaceArea(const TriangleMesh& mesh);
double enclosedVolume(const TriangleMesh& mesh);

}  // namespace fmp
