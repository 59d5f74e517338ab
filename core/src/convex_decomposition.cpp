// Concave link meshes as a bounded number of conservative convex pieces (CGAL simplification,
// HACD, volume-cost merging), cached on disk by content hash.
#include "fmp/core/convex_decomposition.h"

#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "fmp/core/cache.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/log.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/tessellate.h"
#include "mesh_simplify.h"

namespace fmp {
namespace fs = std::filesystem;
namespace {

/// Bumped whenever the decomposition itself changes, so old cache files are not reused.
constexpr int kAlgorithmVersion = 3;

std::string settingsText(const ConvexDecompositionSettings& s) {
  std::ostringstream settings;
  settings.precision(17);
  settings << "|v" << kAlgorithmVersion << "|" << s.concave_share << "|" << s.max_concavity << "|"
           << s.max_vertices_per_piece << "|" << s.min_gap_m << "|" << s.max_decomposition_triangles
           << "|" << s.max_pieces << "|" << s.merge_volume_share;
  return settings.str();
}

std::string meshKey(const TriangleMesh& mesh, const ConvexDecompositionSettings& s) {
  std::string bytes;
  bytes.reserve(mesh.vertices.size() * 24 + mesh.faces.size() * 12 + 64);
  for (const Eigen::Vector3d& v : mesh.vertices)
    bytes.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double));
  for (const Eigen::Vector3i& f : mesh.faces)
    bytes.append(reinterpret_cast<const char*>(f.data()), 3 * sizeof(int));
  return hashDigits(contentHash(bytes + settingsText(s)));  // a file name: digits only
}

nlohmann::json toJson(const ConvexDecomposition& d) {
  nlohmann::json pieces = nlohmann::json::array();
  for (const TriangleMesh& p : d.pieces) {
    nlohmann::json v = nlohmann::json::array(), f = nlohmann::json::array();
    for (const Eigen::Vector3d& x : p.vertices) v.push_back({x.x(), x.y(), x.z()});
    for (const Eigen::Vector3i& t : p.faces) f.push_back({t.x(), t.y(), t.z()});
    pieces.push_back({{"vertices", v}, {"faces", f}});
  }
  return {{"key", d.key},
          {"decomposed", d.decomposed},
          {"mesh_volume", d.mesh_volume},
          {"hull_volume", d.hull_volume},
          {"triangles", d.triangles},
          {"decomposed_triangles", d.decomposed_triangles},
          {"gap_m", d.gap_m},
          {"simplification_error_m", d.simplification_error_m},
          {"hacd_pieces", d.hacd_pieces},
          {"seconds", d.seconds},
          {"pieces", pieces}};
}

bool fromJson(const nlohmann::json& j, const std::string& key, ConvexDecomposition& d) {
  if (!j.is_object() || j.value("key", "") != key || !j.contains("pieces")) return false;
  d.key = key;
  d.decomposed = j.at("decomposed").get<bool>();
  d.mesh_volume = j.at("mesh_volume").get<double>();
  d.hull_volume = j.at("hull_volume").get<double>();
  d.triangles = j.value("triangles", 0);
  d.decomposed_triangles = j.value("decomposed_triangles", 0);
  d.gap_m = j.value("gap_m", 0.0);
  d.simplification_error_m = j.value("simplification_error_m", 0.0);
  d.hacd_pieces = j.value("hacd_pieces", 0);
  d.seconds = j.value("seconds", 0.0);
  for (const auto& p : j.at("pieces")) {
    TriangleMesh m;
    for (const auto& v : p.at("vertices"))
      m.vertices.emplace_back(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    for (const auto& f : p.at("faces"))
      m.faces.emplace_back(f[0].get<int>(), f[1].get<int>(), f[2].get<int>());
    if (m.vertices.size() < 4 || m.faces.empty()) return false;
    d.pieces.push_back(std::move(m));
  }
  return !d.pieces.empty();
}

/// The mesh with coincident vertices merged (STL stores every triangle's corners apart; HACD
/// needs the shared edges) and the triangles that collapse dropped.
TriangleMesh welded(const TriangleMesh& mesh) {
  Eigen::Vector3d lo = mesh.vertices.front(), hi = mesh.vertices.front();
  for (const Eigen::Vector3d& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double cell = std::max((hi - lo).maxCoeff(), 1e-12) * 1e-9;
  std::map<std::array<long long, 3>, int> index;
  std::vector<int> remap(mesh.vertices.size());
  TriangleMesh out;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d g = ((mesh.vertices[i] - lo) / cell).array().round();
    const std::array<long long, 3> key{static_cast<long long>(g.x()), static_cast<long long>(g.y()),
                                       static_cast<long long>(g.z())};
    const auto [it, added] = index.emplace(key, static_cast<int>(out.vertices.size()));
    if (added) out.vertices.push_back(mesh.vertices[i]);
    remap[i] = it->second;
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3i g(remap[static_cast<size_t>(f[0])], remap[static_cast<size_t>(f[1])],
                            remap[static_cast<size_t>(f[2])]);
    if (g[0] != g[1] && g[1] != g[2] && g[0] != g[2]) out.faces.push_back(g);
  }
  return out;
}

/// HACD on the mesh mapped into [0, 1000]³ (the range HACD's concavity is measured in).
std::vector<TriangleMesh> hacdPieces(const TriangleMesh& mesh, double whole_volume,
                                     const ConvexDecompositionSettings& s) {
  Eigen::Vector3d lo = mesh.vertices.front(), hi = mesh.vertices.front();
  for (const Eigen::Vector3d& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double extent = (hi - lo).maxCoeff();
  const double scale = 1000.0 / extent;
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
  points.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    const Eigen::Vector3d u = (v - lo) * scale;
    points.emplace_back(u.x(), u.y(), u.z());
  }
  for (const Eigen::Vector3i& f : mesh.faces) triangles.emplace_back(f.x(), f.y(), f.z());
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(1);
  hacd.SetNVerticesPerCH(static_cast<size_t>(s.max_vertices_per_piece));
  hacd.SetConcavity(s.max_concavity * 1000.0);
  hacd.SetAddExtraDistPoints(true);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(true);
  if (!hacd.Compute()) return {};
  std::vector<TriangleMesh> out;
  for (size_t c = 0; c < hacd.GetNClusters(); ++c) {
    std::vector<HACD::Vec3<HACD::Real>> p(hacd.GetNPointsCH(c));
    std::vector<HACD::Vec3<long>> t(hacd.GetNTrianglesCH(c));
    if (p.size() < 4 || !hacd.GetCH(c, p.data(), t.data())) continue;
    TriangleMesh piece;
    for (const auto& x : p)
      piece.vertices.push_back(lo + Eigen::Vector3d(x.X(), x.Y(), x.Z()) / scale);
    // The cluster's points, hulled again in metres: faces outward and the piece exactly convex.
    // A flat piece (a cluster of coplanar faces) adds no volume and would span gaps in its plane.
    TriangleMesh hull = convexHull(piece);
    if (meshVolume(hull) > 1e-6 * whole_volume) out.push_back(std::move(hull));
  }
  return out;
}

/// The deepest gap the hull closes: the largest distance from a point of the hull's surface to
/// the mesh (m), over seeded samples.
double gapDepth(const TriangleMesh& hull, const internal::SurfaceDistance& mesh_surface) {
  double deepest = 0.0;
  for (const Eigen::Vector3d& p : sampleTriangles(hull, 4000, 0x9a9))
    deepest = std::max(deepest, mesh_surface.distance(p));
  return deepest;
}

TriangleMesh hullOfBoth(const TriangleMesh& a, const TriangleMesh& b) {
  TriangleMesh both;
  both.vertices = a.vertices;
  both.vertices.insert(both.vertices.end(), b.vertices.begin(), b.vertices.end());
  return convexHull(both);
}

/// Merges the pair whose hull adds the least volume, while more than `max_pieces` are left or
/// a merge adds less than `cheap_m3`.
std::vector<TriangleMesh> mergePieces(std::vector<TriangleMesh> pieces, int max_pieces,
                                      double cheap_m3) {
  std::vector<double> volume;
  for (const TriangleMesh& p : pieces) volume.push_back(meshVolume(p));
  const size_t n = pieces.size();
  std::vector<std::vector<double>> cost(n, std::vector<double>(n, 0.0));
  auto pairCost = [&](size_t i, size_t j) {
    return meshVolume(hullOfBoth(pieces[i], pieces[j])) - volume[i] - volume[j];
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) cost[i][j] = pairCost(i, j);
  std::vector<bool> alive(n, true);
  size_t left = n;
  while (left > 1) {
    size_t bi = 0, bj = 0;
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      if (!alive[i]) continue;
      for (size_t j = i + 1; j < n; ++j) {
        if (alive[j] && cost[i][j] < best) {
          best = cost[i][j];
          bi = i;
          bj = j;
        }
      }
    }
    if (left <= static_cast<size_t>(max_pieces) && !(best < cheap_m3)) break;
    pieces[bi] = hullOfBoth(pieces[bi], pieces[bj]);
    volume[bi] = meshVolume(pieces[bi]);
    alive[bj] = false;
    --left;
    for (size_t k = 0; k < n; ++k) {
      if (!alive[k] || k == bi) continue;
      (k < bi ? cost[k][bi] : cost[bi][k]) = pairCost(std::min(k, bi), std::max(k, bi));
    }
  }
  std::vector<TriangleMesh> out;
  for (size_t i = 0; i < n; ++i)
    if (alive[i]) out.push_back(std::move(pieces[i]));
  return out;
}

/// Face planes of a convex piece (outward normal n, offset d: n·x <= d inside).
std::vector<std::pair<Eigen::Vector3d, double>> facePlanes(const TriangleMesh& piece) {
  std::vector<std::pair<Eigen::Vector3d, double>> planes;
  for (const Eigen::Vector3i& f : piece.faces) {
    const Eigen::Vector3d& a = piece.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3d n = (piece.vertices[static_cast<size_t>(f[1])] - a)
                                  .cross(piece.vertices[static_cast<size_t>(f[2])] - a);
    if (n.norm() > 0) planes.emplace_back(n.normalized(), n.normalized().dot(a));
  }
  return planes;
}

/// For each point outside every piece (by more than `tolerance_m`), the piece it is nearest to
/// by its farthest face plane, and that distance.
std::vector<std::pair<size_t, double>> outsidePoints(const std::vector<TriangleMesh>& pieces,
                                                     const std::vector<Eigen::Vector3d>& points,
                                                     double tolerance_m,
                                                     std::vector<size_t>* which_points) {
  std::vector<std::vector<std::pair<Eigen::Vector3d, double>>> planes;
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const TriangleMesh& p : pieces) {
    planes.push_back(facePlanes(p));
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& v : p.vertices) box.extend(v);
    boxes.push_back(box);
  }
  std::vector<std::pair<size_t, double>> out;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    double nearest = std::numeric_limits<double>::infinity();
    size_t which = 0;
    for (size_t k = 0; k < pieces.size() && nearest > tolerance_m; ++k) {
      // A point inside the piece is inside its box: most points are settled by one box.
      if (nearest < std::numeric_limits<double>::infinity() &&
          boxes[k].exteriorDistance(p) >= nearest)
        continue;
      double outside = -std::numeric_limits<double>::infinity();
      for (const auto& [n, d] : planes[k]) outside = std::max(outside, n.dot(p) - d);
      if (outside < nearest) {
        nearest = outside;
        which = k;
      }
    }
    if (nearest > tolerance_m) {
      out.emplace_back(which, nearest);
      if (which_points) which_points->push_back(i);
    }
  }
  return out;
}

/// Inflates the convex piece about its centroid until every point lies inside it: each face
/// plane moves out by at least the farthest point's distance outside it, plus `tolerance_m`.
void inflateToCover(TriangleMesh& piece, const std::vector<Eigen::Vector3d>& points,
                    double tolerance_m) {
  const std::vector<std::pair<Eigen::Vector3d, double>> planes = facePlanes(piece);
  double residual = 0.0;
  for (const Eigen::Vector3d& p : points) {
    double outside = -std::numeric_limits<double>::infinity();
    for (const auto& [n, d] : planes) outside = std::max(outside, n.dot(p) - d);
    residual = std::max(residual, outside);
  }
  if (!(residual > 0)) return;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : piece.vertices) centroid += v;
  centroid /= static_cast<double>(piece.vertices.size());
  double nearest_face = std::numeric_limits<double>::infinity();
  for (const auto& [n, d] : planes) nearest_face = std::min(nearest_face, d - n.dot(centroid));
  if (!(nearest_face > 0)) return;
  const double scale = 1.0 + 2.0 * (residual + tolerance_m) / nearest_face;
  for (Eigen::Vector3d& v : piece.vertices) v = centroid + (v - centroid) * scale;
}

/// Grows the pieces until every point lies inside one: a point outside all of them joins the
/// piece it is nearest to, whose hull is recomputed; what the hull computer's rounding then
/// still leaves out is covered by inflating that piece about its centroid until every face
/// plane has moved out by the largest residual (the stated bound of the inflation).
void coverPoints(std::vector<TriangleMesh>& pieces, const std::vector<Eigen::Vector3d>& points,
                 double tolerance_m) {
  std::vector<size_t> indices;
  const std::vector<std::pair<size_t, double>> outside =
      outsidePoints(pieces, points, tolerance_m, &indices);
  std::vector<std::vector<Eigen::Vector3d>> extra(pieces.size());
  for (size_t i = 0; i < outside.size(); ++i) extra[outside[i].first].push_back(points[indices[i]]);
  std::vector<Eigen::Vector3d> missed;
  for (size_t k = 0; k < pieces.size(); ++k) {
    if (extra[k].empty()) continue;
    TriangleMesh grown = pieces[k];
    grown.vertices.insert(grown.vertices.end(), extra[k].begin(), extra[k].end());
    pieces[k] = convexHull(grown);
    missed.insert(missed.end(), extra[k].begin(), extra[k].end());
  }
  std::vector<std::vector<Eigen::Vector3d>> still(pieces.size());
  std::vector<size_t> which;
  const auto left = outsidePoints(pieces, missed, tolerance_m, &which);
  for (size_t i = 0; i < left.size(); ++i) still[left[i].first].push_back(missed[which[i]]);
  for (size_t k = 0; k < pieces.size(); ++k) inflateToCover(pieces[k], still[k], tolerance_m);
}

/// The hull of the points with at most `max_vertices` vertices that still contains every point:
/// the hull of that many of its vertices, chosen greedily (the farthest outside the hull so far,
/// as quickhull would), inflated about its centroid until the vertices left out are inside
/// (each face plane moves out by at least twice the farthest one's distance). Bullet's GJK
/// walks every vertex of a hull for each support point, and a vendor mesh's hull has hundreds.
TriangleMesh boundedHull(const TriangleMesh& points, int max_vertices) {
  const TriangleMesh full = convexHull(points);
  if (static_cast<int>(full.vertices.size()) <= max_vertices || max_vertices < 6) return full;
  // Start from the extremes along the axes, then add the farthest vertex outside.
  std::vector<bool> taken(full.vertices.size(), false);
  TriangleMesh chosen;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      size_t best = 0;
      for (size_t v = 1; v < full.vertices.size(); ++v)
        if (sign * full.vertices[v][axis] > sign * full.vertices[best][axis]) best = v;
      if (!taken[best]) chosen.vertices.push_back(full.vertices[best]);
      taken[best] = true;
    }
  }
  TriangleMesh inner = convexHull(chosen);
  while (static_cast<int>(chosen.vertices.size()) < max_vertices) {
    const std::vector<std::pair<Eigen::Vector3d, double>> planes = facePlanes(inner);
    size_t farthest = 0;
    double offset = 0.0;
    for (size_t v = 0; v < full.vertices.size(); ++v) {
      if (taken[v]) continue;
      double outside = -std::numeric_limits<double>::infinity();
      for (const auto& [n, d] : planes) outside = std::max(outside, n.dot(full.vertices[v]) - d);
      if (outside > offset) {
        offset = outside;
        farthest = v;
      }
    }
    if (!(offset > 0)) break;
    taken[farthest] = true;
    chosen.vertices.push_back(full.vertices[farthest]);
    inner = convexHull(chosen);
  }
  if (inner.vertices.size() < 4) return full;
  inflateToCover(inner, full.vertices, 0.0);
  return inner;
}

}  // namespace

LinkMeshMode linkMeshModeFromName(const std::string& name) {
  if (name == "hull") return LinkMeshMode::Hull;
  if (name == "pieces") return LinkMeshMode::Pieces;
  throw Error("link meshes: expected hull or pieces, got '" + name + "'");
}

const char* linkMeshModeName(LinkMeshMode mode) {
  return mode == LinkMeshMode::Hull ? "hull" : "pieces";
}

double meshVolume(const TriangleMesh& mesh) {
  double six_v = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<size_t>(f[1])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<size_t>(f[2])];
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

TriangleMesh convexHull(const TriangleMesh& mesh) {
  std::vector<double> coords;
  coords.reserve(mesh.vertices.size() * 3);
  for (const Eigen::Vector3d& v : mesh.vertices) coords.insert(coords.end(), {v.x(), v.y(), v.z()});
  btConvexHullComputer hull;
  hull.compute(coords.data(), static_cast<int>(3 * sizeof(double)),
               static_cast<int>(mesh.vertices.size()), 0, 0);
  TriangleMesh out;
  for (int i = 0; i < hull.vertices.size(); ++i) {
    out.vertices.emplace_back(hull.vertices[i].x(), hull.vertices[i].y(), hull.vertices[i].z());
  }
  for (int f = 0; f < hull.faces.size(); ++f) {
    // Each face is a counter-clockwise edge loop; fan it into triangles.
    const btConvexHullComputer::Edge* first = &hull.edges[hull.faces[f]];
    const int v0 = first->getSourceVertex();
    const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace();
    while (e->getTargetVertex() != v0) {
      out.faces.emplace_back(v0, e->getSourceVertex(), e->getTargetVertex());
      e = e->getNextEdgeOfFace();
    }
  }
  return out;
}

namespace {

std::optional<ConvexDecomposition> readCached(const fs::path& file, const std::string& key,
                                              const std::string& source) {
  if (file.empty() || !fs::is_regular_file(file)) return std::nullopt;
  try {
    ConvexDecomposition cached;
    if (fromJson(nlohmann::json::parse(readCacheFile(file)), key, cached)) {
      cached.from_cache = true;
      return cached;
    }
  } catch (const std::exception&) {
  }
  spdlog::warn("{}: convex piece cache {} is unreadable; decomposing again", source, file.string());
  return std::nullopt;
}

}  // namespace

ConvexDecomposition decomposeMeshFile(const std::string& path, const Eigen::Vector3d& scale,
                                      const std::string& source,
                                      const ConvexDecompositionSettings& settings) {
  const fs::path folder = cacheFolder("convex", settings.cache_dir);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  if (in) bytes << in.rdbuf();
  std::ostringstream scale_text;
  scale_text.precision(17);
  scale_text << "|file|" << scale.x() << "," << scale.y() << "," << scale.z();
  const std::string file_key =
      "file-" + hashDigits(contentHash(bytes.str() + scale_text.str() + settingsText(settings)));
  const fs::path index = folder.empty() ? fs::path() : folder / (file_key + ".json");
  if (!index.empty() && fs::is_regular_file(index)) {
    const nlohmann::json j = nlohmann::json::parse(readCacheFile(index), nullptr, false);
    if (j.is_object() && j.value("mesh_key", "").size() > 0) {
      const std::string key = j["mesh_key"].get<std::string>();
      if (std::optional<ConvexDecomposition> d = readCached(folder / (key + ".json"), key, source))
        return *d;
    }
  }
  const ConvexDecomposition d = decomposeConvex(loadMesh(path, scale), source, settings);
  if (!index.empty()) writeCacheFile(index, nlohmann::json{{"mesh_key", d.key}}.dump() + "\n");
  return d;
}

ConvexDecomposition decomposeConvex(const TriangleMesh& mesh, const std::string& source,
                                    const ConvexDecompositionSettings& settings) {
  if (mesh.vertices.size() < 4 || mesh.faces.empty())
    throw Error(source + ": mesh has no volume to decompose");
  ConvexDecomposition d;
  d.key = meshKey(mesh, settings);
  const fs::path folder = cacheFolder("convex", settings.cache_dir);
  const fs::path file = folder.empty() ? fs::path() : folder / (d.key + ".json");
  if (std::optional<ConvexDecomposition> cached = readCached(file, d.key, source)) return *cached;
  const auto started = std::chrono::steady_clock::now();
  auto stage = [&, last = started](const char* what) mutable {
    const auto now = std::chrono::steady_clock::now();
    spdlog::debug("{}: {} in {:.3f} s", source, what,
                  std::chrono::duration<double>(now - last).count());
    last = now;
  };
  const TriangleMesh solid = welded(mesh);
  const TriangleMesh hull = convexHull(solid);
  stage("welding and hull");
  d.triangles = static_cast<int>(solid.faces.size());
  d.mesh_volume = meshVolume(solid);
  d.hull_volume = meshVolume(hull);
  const bool closed = d.mesh_volume > 0 && d.mesh_volume <= d.hull_volume * (1 + 1e-6);
  if (!closed) {
    spdlog::warn(
        "{}: mesh is not closed and outward-facing (volume {} m³ against its hull's {} m³); its "
        "convex hull is used",
        source, d.mesh_volume, d.hull_volume);
  }
  if (closed && d.hull_volume - d.mesh_volume > settings.concave_share * d.hull_volume) {
    d.gap_m = gapDepth(hull, internal::SurfaceDistance(solid));
    stage("gap depth");
  }
  if (d.gap_m > settings.min_gap_m) {
    TriangleMesh work = solid;
    if (d.triangles > settings.max_decomposition_triangles) {
      if (std::optional<TriangleMesh> simple = internal::simplifyClosedMesh(
              solid, static_cast<size_t>(settings.max_decomposition_triangles))) {
        work = std::move(*simple);
        const internal::SurfaceDistance simple_surface(work);
        for (const Eigen::Vector3d& v : solid.vertices)
          d.simplification_error_m = std::max(d.simplification_error_m, simple_surface.distance(v));
        stage("simplification");
      } else {
        spdlog::warn(
            "{}: {} triangles that CGAL cannot read as a closed 2-manifold; decomposing "
            "them unsimplified (slow)",
            source, d.triangles);
      }
    }
    d.decomposed_triangles = static_cast<int>(work.faces.size());
    std::vector<TriangleMesh> pieces = hacdPieces(work, d.hull_volume, settings);
    d.hacd_pieces = static_cast<int>(pieces.size());
    stage("HACD");
    if (!pieces.empty()) {
      pieces = mergePieces(std::move(pieces), std::max(1, settings.max_pieces),
                           settings.merge_volume_share * d.hull_volume);
      stage("merging");
      Eigen::AlignedBox3d bounds;
      for (const Eigen::Vector3d& v : solid.vertices) bounds.extend(v);
      // Rounding of the hull computer, not a tolerance of the fit.
      coverPoints(pieces, solid.vertices, 1e-9 * std::max(bounds.diagonal().norm(), 1e-3));
      stage("covering");
      d.pieces = std::move(pieces);
      d.decomposed = d.pieces.size() > 1;
    }
  }
  if (!d.decomposed) d.pieces = {hull};
  for (TriangleMesh& piece : d.pieces) piece = boundedHull(piece, settings.max_vertices_per_piece);
  stage("bounding the vertices");
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!file.empty()) writeCacheFile(file, toJson(d).dump() + "\n");
  return d;
}

}  // namespace fmp
