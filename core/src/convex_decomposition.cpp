// Concave link meshes as convex pieces (HACD), cached on disk by content hash.
#include "fmp/core/convex_decomposition.h"

#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/log.h"

namespace fmp {
namespace fs = std::filesystem;
namespace {

/// Bumped whenever the decomposition itself changes, so old cache files are not reused.
constexpr int kAlgorithmVersion = 1;

std::string meshKey(const TriangleMesh& mesh, const ConvexDecompositionSettings& s) {
  std::string bytes;
  bytes.reserve(mesh.vertices.size() * 24 + mesh.faces.size() * 12 + 64);
  for (const Eigen::Vector3d& v : mesh.vertices)
    bytes.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double));
  for (const Eigen::Vector3i& f : mesh.faces)
    bytes.append(reinterpret_cast<const char*>(f.data()), 3 * sizeof(int));
  std::ostringstream settings;
  settings.precision(17);
  settings << "|v" << kAlgorithmVersion << "|" << s.concave_share << "|" << s.max_concavity << "|"
           << s.max_vertices_per_piece;
  return hashDigits(contentHash(bytes + settings.str()));  // a file name: digits only
}

fs::path cacheFolder(const ConvexDecompositionSettings& s) {
  if (!s.cache_dir.empty()) return fs::path(s.cache_dir) / "convex";
  if (const char* d = std::getenv("FMP_CACHE_DIR"); d && *d) return fs::path(d) / "convex";
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return fs::path(d) / "fmp" / "convex";
  if (const char* d = std::getenv("HOME"); d && *d)
    return fs::path(d) / ".cache" / "fmp" / "convex";
  return {};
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
          {"pieces", pieces}};
}

bool fromJson(const nlohmann::json& j, const std::string& key, ConvexDecomposition& d) {
  if (!j.is_object() || j.value("key", "") != key || !j.contains("pieces")) return false;
  d.key = key;
  d.decomposed = j.at("decomposed").get<bool>();
  d.mesh_volume = j.at("mesh_volume").get<double>();
  d.hull_volume = j.at("hull_volume").get<double>();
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

/// Writes through a temporary file and a rename, so a reader never sees half a file.
void writeCache(const fs::path& file, const ConvexDecomposition& d) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return;
  const fs::path tmp = file.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    if (!out) return;
    out << toJson(d).dump() << "\n";
    if (!out) return;
  }
  fs::rename(tmp, file, ec);
  if (ec) fs::remove(tmp, ec);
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

ConvexDecomposition decomposeConvex(const TriangleMesh& mesh, const std::string& source,
                                    const ConvexDecompositionSettings& settings) {
  if (mesh.vertices.size() < 4 || mesh.faces.empty())
    throw Error(source + ": mesh has no volume to decompose");
  ConvexDecomposition d;
  d.key = meshKey(mesh, settings);
  const fs::path folder = cacheFolder(settings);
  const fs::path file = folder.empty() ? fs::path() : folder / (d.key + ".json");
  if (!file.empty() && fs::is_regular_file(file)) {
    try {
      std::ifstream in(file);
      ConvexDecomposition cached;
      if (fromJson(nlohmann::json::parse(in), d.key, cached)) {
        cached.from_cache = true;
        return cached;
      }
    } catch (const std::exception&) {
    }
    spdlog::warn("{}: convex piece cache {} is unreadable; decomposing again", source,
                 file.string());
  }
  const TriangleMesh solid = welded(mesh);
  const TriangleMesh hull = convexHull(solid);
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
    d.pieces = hacdPieces(solid, d.hull_volume, settings);
    d.decomposed = d.pieces.size() > 1;
  }
  if (!d.decomposed) d.pieces = {hull};
  if (!file.empty()) writeCache(file, d);
  return d;
}

}  // namespace fmp
