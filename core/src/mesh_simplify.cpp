// CGAL's edge-collapse simplification and point-to-surface distances (see mesh_simplify.h).
#include "mesh_simplify.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <array>
#include <cmath>

namespace fmp::internal {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Surface = CGAL::Surface_mesh<Point>;

Point toPoint(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

std::optional<TriangleMesh> simplifyClosedMesh(const TriangleMesh& mesh, size_t max_faces) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  std::vector<Point> points;
  points.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) points.push_back(toPoint(v));
  std::vector<std::array<size_t, 3>> faces;
  faces.reserve(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) {
    faces.push_back(
        {static_cast<size_t>(f[0]), static_cast<size_t>(f[1]), static_cast<size_t>(f[2])});
  }
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces)) return std::nullopt;
  Surface surface;
  PMP::polygon_soup_to_polygon_mesh(points, faces, surface);
  if (!CGAL::is_closed(surface) || !CGAL::is_triangle_mesh(surface)) return std::nullopt;
  namespace SMS = CGAL::Surface_mesh_simplification;
  // A closed triangle mesh has 3/2 edges per face (CGAL 5.5 counts edges, not faces).
  SMS::Count_stop_predicate<Surface> stop(max_faces * 3 / 2);
  SMS::edge_collapse(surface, stop);
  surface.collect_garbage();

  TriangleMesh out;
  out.vertices.reserve(surface.number_of_vertices());
  std::vector<int> index(surface.num_vertices(), -1);
  for (Surface::Vertex_index v : surface.vertices()) {
    index[v] = static_cast<int>(out.vertices.size());
    const Point& p = surface.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (Surface::Face_index f : surface.faces()) {
    Eigen::Vector3i tri;
    int k = 0;
    for (Surface::Vertex_index v : CGAL::vertices_around_face(surface.halfedge(f), surface))
      tri[k++] = index[v];
    out.faces.push_back(tri);
  }
  return out;
}

struct SurfaceDistance::Tree {
  using Triangles = std::vector<Kernel::Triangle_3>;
  using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
  using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  Triangles triangles;
  AabbTree tree;
};

SurfaceDistance::SurfaceDistance(const TriangleMesh& mesh) : tree_(std::make_unique<Tree>()) {
  tree_->triangles.reserve(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) {
    tree_->triangles.emplace_back(toPoint(mesh.vertices[static_cast<size_t>(f[0])]),
                                  toPoint(mesh.vertices[static_cast<size_t>(f[1])]),
                                  toPoint(mesh.vertices[static_cast<size_t>(f[2])]));
  }
  tree_->tree.insert(tree_->triangles.begin(), tree_->triangles.end());
  tree_->tree.accelerate_distance_queries();
}

SurfaceDistance::~SurfaceDistance() = default;

double SurfaceDistance::distance(const Eigen::Vector3d& p) const {
  return std::sqrt(tree_->tree.squared_distance(toPoint(p)));
}

}  // namespace fmp::internal
