// Closed triangle meshes of boxes, cylinders, spheres and capsules.
#include "fmp/core/tessellate.h"

#include <algorithm>
#include <cmath>

#include "fmp/core/rng.h"

namespace fmp {
namespace {

TriangleMesh boxMesh(const Eigen::Vector3d& size) {
  TriangleMesh m;
  const Eigen::Vector3d h = size / 2;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  }
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

/// A surface of revolution about z: `profile` lists (radius, z) from the bottom pole to the
/// top pole; the first and last radius must be 0 (poles).
TriangleMesh revolve(const std::vector<std::pair<double, double>>& profile, int segments) {
  TriangleMesh m;
  const int rings = static_cast<int>(profile.size());
  m.vertices.emplace_back(0, 0, profile.front().second);
  for (int r = 1; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.vertices.emplace_back(profile[static_cast<size_t>(r)].first * std::cos(a),
                              profile[static_cast<size_t>(r)].first * std::sin(a),
                              profile[static_cast<size_t>(r)].second);
    }
  }
  m.vertices.emplace_back(0, 0, profile.back().second);
  const int top = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) m.faces.emplace_back(0, ring(1, s + 1), ring(1, s));
  for (int r = 1; r + 2 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      m.faces.emplace_back(ring(r, s), ring(r, s + 1), ring(r + 1, s + 1));
      m.faces.emplace_back(ring(r, s), ring(r + 1, s + 1), ring(r + 1, s));
    }
  }
  for (int s = 0; s < segments; ++s)
    m.faces.emplace_back(top, ring(rings - 2, s), ring(rings - 2, s + 1));
  return m;
}

}  // namespace

TriangleMesh tessellate(const Shape& shape, int segments) {
  segments = std::max(segments, 3);
  if (const auto* b = std::get_if<Box>(&shape)) return boxMesh(b->size_m);
  if (const auto* c = std::get_if<Cylinder>(&shape)) {
    const double h = c->length_m / 2;
    return revolve({{0, -h}, {c->radius_m, -h}, {c->radius_m, h}, {0, h}}, segments);
  }
  const int half = std::max(segments / 4, 2);
  auto capsule = [&](double radius, double half_length) {
    std::vector<std::pair<double, double>> profile{{0, -half_length - radius}};
    for (int i = 1; i <= half; ++i) {
      const double a = -M_PI / 2 + M_PI / 2 * i / half;
      profile.emplace_back(radius * std::cos(a), -half_length + radius * std::sin(a));
    }
    for (int i = half; i >= 1; --i) {
      const double a = M_PI / 2 - M_PI / 2 * i / half;
      profile.emplace_back(radius * std::cos(a), half_length + radius * std::sin(a));
    }
    if (half_length == 0) profile.erase(profile.begin() + half + 1);  // one equator ring
    profile.emplace_back(0, half_length + radius);
    return revolve(profile, segments);
  };
  if (const auto* s = std::get_if<Sphere>(&shape)) return capsule(s->radius_m, 0.0);
  if (const auto* c = std::get_if<Capsule>(&shape)) return capsule(c->radius_m, c->length_m / 2);
  return *std::get<Mesh>(shape).mesh;
}

void appendTransformed(TriangleMesh& out, const TriangleMesh& part,
                       const Eigen::Isometry3d& out_T_part) {
  const int offset = static_cast<int>(out.vertices.size());
  for (const Eigen::Vector3d& v : part.vertices) out.vertices.push_back(out_T_part * v);
  for (const Eigen::Vector3i& f : part.faces)
    out.faces.emplace_back(f + Eigen::Vector3i::Constant(offset));
}

std::vector<Eigen::Vector3d> sampleTriangles(const TriangleMesh& mesh, int count, uint64_t seed) {
  std::vector<double> cumulative;
  cumulative.reserve(mesh.faces.size());
  double total = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(f[0])];
    total += 0.5 * (mesh.vertices[static_cast<size_t>(f[1])] - a)
                       .cross(mesh.vertices[static_cast<size_t>(f[2])] - a)
                       .norm();
    cumulative.push_back(total);
  }
  std::vector<Eigen::Vector3d> out;
  if (!(total > 0) || count <= 0) return out;
  Rng rng(seed);
  out.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const size_t t =
        std::min(static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(),
                                                      uniform01(rng) * total) -
                                     cumulative.begin()),
                 cumulative.size() - 1);
    double u = uniform01(rng), v = uniform01(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Eigen::Vector3i& f = mesh.faces[t];
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(f[0])];
    out.push_back(a + u * (mesh.vertices[static_cast<size_t>(f[1])] - a) +
                  v * (mesh.vertices[static_cast<size_t>(f[2])] - a));
  }
  return out;
}

}  // namespace fmp
