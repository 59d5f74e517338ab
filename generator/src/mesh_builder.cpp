// CGAL Surface_mesh construction of object meshes: corefinement unions and differences.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <algorithm>
#include <map>

#include "fmp/core/tessellate.h"
#include "fmp/generator/objects.h"

namespace fmp::generator {
namespace {

// Exact constructions: touching and coplanar boards (shelves, cubbies) crash corefinement
// with inexact constructions; exact arithmetic keeps every union well defined.
using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

SurfaceMesh toCgal(const TriangleMesh& mesh) {
  SurfaceMesh out;
  std::vector<SurfaceMesh::Vertex_index> v;
  v.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& p : mesh.vertices)
    v.push_back(out.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
  for (const Eigen::Vector3i& f : mesh.faces) {
    out.add_face(v[static_cast<size_t>(f[0])], v[static_cast<size_t>(f[1])],
                 v[static_cast<size_t>(f[2])]);
  }
  return out;
}

/// Sorts vertices (lexicographically) and faces, so the output does not depend on the order in
/// which corefinement happened to create elements (it varies between runs).
TriangleMesh canonical(const TriangleMesh& in) {
  std::vector<int> order(in.vertices.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  auto less = [&](int a, int b) {
    const Eigen::Vector3d& p = in.vertices[static_cast<size_t>(a)];
    const Eigen::Vector3d& q = in.vertices[static_cast<size_t>(b)];
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  };
  std::stable_sort(order.begin(), order.end(), less);
  TriangleMesh out;
  std::vector<int> remap(in.vertices.size());
  for (size_t i = 0; i < order.size(); ++i) {
    remap[static_cast<size_t>(order[i])] = static_cast<int>(i);
    out.vertices.push_back(in.vertices[static_cast<size_t>(order[i])]);
  }
  for (const Eigen::Vector3i& f : in.faces) {
    Eigen::Vector3i g(remap[static_cast<size_t>(f[0])], remap[static_cast<size_t>(f[1])],
                      remap[static_cast<size_t>(f[2])]);
    // Rotate (keeping the orientation) so the smallest index comes first.
    while (g[0] > g[1] || g[0] > g[2]) g = Eigen::Vector3i(g[1], g[2], g[0]);
    out.faces.push_back(g);
  }
  std::sort(out.faces.begin(), out.faces.end(),
            [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
              return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
            });
  return out;
}

TriangleMesh fromCgal(SurfaceMesh mesh) {
  PMP::triangulate_faces(mesh);
  TriangleMesh out;
  std::map<SurfaceMesh::Vertex_index, int> index;
  for (SurfaceMesh::Vertex_index v : mesh.vertices()) {
    const Kernel::Point_3& p = mesh.point(v);
    index[v] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                              CGAL::to_double(p.z()));
  }
  for (SurfaceMesh::Face_index f : mesh.faces()) {
    Eigen::Vector3i tri;
    int k = 0;
    for (SurfaceMesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (k < 3) tri[k] = index[v];
      ++k;
    }
    if (k == 3) out.faces.push_back(tri);
  }
  return canonical(out);
}

SurfaceMesh placed(const Shape& shape, const Eigen::Isometry3d& pose) {
  TriangleMesh m;
  appendTransformed(m, tessellate(shape, 20), pose);
  return toCgal(m);
}

}  // namespace

TriangleMesh objectMesh(const ObjectGeometry& object, std::string* report) {
  const std::vector<Obstacle>& solids =
      object.mesh_solids.empty() ? object.parts : object.mesh_solids;
  std::string how = solids.size() > 1 ? "union" : "single";
  SurfaceMesh result;
  std::vector<SurfaceMesh> loose;  // parts corefinement refused to merge
  bool first = true;
  for (const Obstacle& part : solids) {
    SurfaceMesh m = placed(part.shape, part.base_T_shape);
    if (first) {
      result = std::move(m);
      first = false;
      continue;
    }
    SurfaceMesh merged;
    bool ok = false;
    try {
      ok = PMP::corefine_and_compute_union(result, m, merged);
    } catch (const std::exception&) {
      ok = false;
    }
    if (ok) {
      result = std::move(merged);
    } else {
      loose.push_back(std::move(m));
      how = "concatenated";
    }
  }
  // Cavities cut the solids; a lid (a part beyond the solids) is added afterwards.
  for (const PlacedShape& cavity : object.cavities) {
    SurfaceMesh hole = placed(cavity.shape, cavity.parent_T_shape);
    SurfaceMesh cut;
    bool ok = false;
    try {
      ok = PMP::corefine_and_compute_difference(result, hole, cut);
    } catch (const std::exception&) {
      ok = false;
    }
    if (ok) {
      result = std::move(cut);
      if (how != "concatenated") how = "difference";
    }
  }
  if (!object.mesh_solids.empty()) {
    for (const Obstacle& part : object.parts) {
      if (part.name != "lid") continue;
      SurfaceMesh lid = placed(part.shape, part.base_T_shape), merged;
      bool ok = false;
      try {
        ok = PMP::corefine_and_compute_union(result, lid, merged);
      } catch (const std::exception&) {
        ok = false;
      }
      if (ok)
        result = std::move(merged);
      else
        loose.push_back(std::move(lid));
    }
  }
  TriangleMesh out = fromCgal(std::move(result));
  for (SurfaceMesh& m : loose) {
    const TriangleMesh part = fromCgal(std::move(m));
    appendTransformed(out, part, Eigen::Isometry3d::Identity());
  }
  if (report != nullptr) *report = how;
  return out;
}

bool isClosedMesh(const TriangleMesh& mesh) {
  if (mesh.faces.empty()) return false;
  const SurfaceMesh m = toCgal(mesh);
  return CGAL::is_closed(m) && m.number_of_faces() == mesh.faces.size();
}

}  // namespace fmp::generator
