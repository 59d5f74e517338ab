// Concave robot link meshes as convex pieces: Bullet collides a robot mesh as a convex hull,
// which fills a gripper's gap between its fingers. A mesh whose hull closes a gap that matters
// is split into a bounded number of convex pieces (HACD, from Debian's libbullet-extras-dev, on
// a CGAL-simplified copy of a large vendor mesh), once per mesh: the pieces are cached on disk
// by the mesh's content hash and the settings, and the result is deterministic. The pieces are
// conservative: every vertex of the original mesh lies inside one of them.
#pragma once

#include <string>
#include <vector>

#include "fmp/core/geometry.h"

namespace fmp {

/// How a robot link mesh is handed to the collision checkers.
enum class LinkMeshMode {
  Hull,    ///< the convex hull of the whole mesh (conservative; closes every gap)
  Pieces,  ///< a mesh whose hull is much larger than itself becomes convex pieces
};

/// "hull" or "pieces"; throws fmp::Error listing the choices.
LinkMeshMode linkMeshModeFromName(const std::string& name);
const char* linkMeshModeName(LinkMeshMode mode);

struct ConvexDecompositionSettings {
  /// A mesh is decomposed when its hull's volume exceeds its own by more than this share of
  /// the hull's volume; below it the hull is kept (most link meshes are nearly convex).
  double concave_share{0.05};
  /// HACD's largest allowed concavity of a piece, as a share of the mesh's largest extent.
  double max_concavity{0.01};
  /// Vertices of each piece (HACD's bound, then enforced on every piece and on a kept hull by
  /// a conservative reduction: Bullet's GJK walks every vertex, and a vendor mesh's hull has
  /// hundreds).
  int max_vertices_per_piece{64};
  /// A mesh is decomposed only where its hull closes a gap: some point of the hull's surface
  /// lies farther than this from the mesh (m). A gap shallower than 8 mm is at most 16 mm wide,
  /// narrower than anything a planner threads between a gripper's fingers, and a nearly convex
  /// housing (a force sensor, a motor) with connectors and fillets stays one hull.
  double min_gap_m{0.008};
  /// A mesh of more triangles is simplified (CGAL edge collapse) to this many before HACD,
  /// whose time grows steeply with the triangle count (measured on a U gripper: 40 k triangles
  /// take minutes, 2,000 take 9 s, 600 take 0.7 s); the pieces are then grown to cover every
  /// original vertex, so the simplification costs tightness, never coverage.
  int max_decomposition_triangles{600};
  /// Most convex pieces per mesh: the pieces that cost the least volume to merge are merged
  /// until this many are left. 8 keeps a gripper's palm, two fingers and their knuckles apart
  /// (a U-shaped link needs 3) and lets a 20-link vendor robot stay near 64 pieces in all,
  /// since most links stay one hull.
  int max_pieces{8};
  /// Pieces are also merged, below `max_pieces`, while a merge adds less than this share of
  /// the mesh hull's volume (HACD splits smooth curved parts into slivers that close no gap).
  double merge_volume_share{0.01};
  /// Cache folder; "" = $FMP_CACHE_DIR, else $XDG_CACHE_HOME/fmp, else ~/.cache/fmp (a
  /// `convex/` folder inside it). Nothing is cached when no folder can be made.
  std::string cache_dir;
};

/// The volume enclosed by a closed, outward-oriented triangle mesh (divergence theorem; m³).
/// Negative or meaningless for an open or inverted mesh.
double meshVolume(const TriangleMesh& mesh);

/// The convex hull of the mesh's vertices as a triangle mesh (Bullet's hull computer).
TriangleMesh convexHull(const TriangleMesh& mesh);

struct ConvexDecomposition {
  std::vector<TriangleMesh> pieces;  ///< convex; one piece (the hull) when not decomposed
  bool decomposed{false};            ///< false: the hull was kept (nearly convex, or not closed)
  double mesh_volume{0.0};
  double hull_volume{0.0};
  std::string key;  ///< content hash of the mesh and settings (the cache key)
  bool from_cache{false};
  int triangles{0};                    ///< of the mesh, coincident vertices merged
  int decomposed_triangles{0};         ///< of the copy HACD split (simplified when large); 0: none
  double gap_m{0.0};                   ///< deepest point of the hull's surface outside the mesh
  double simplification_error_m{0.0};  ///< farthest original vertex from the simplified copy
  int hacd_pieces{0};                  ///< pieces HACD made, before merging
  double seconds{0.0};                 ///< time to decompose (0 when read from the cache)
};

/// Splits a concave closed mesh into at most `max_pieces` convex pieces whose union contains
/// every vertex of the mesh; keeps the hull for a nearly convex mesh, a mesh whose hull closes
/// no gap deeper than `min_gap_m`, or an open mesh (`source` names it in the warning). The same
/// mesh and settings give the same pieces, computed once and then read from the cache.
ConvexDecomposition decomposeConvex(const TriangleMesh& mesh, const std::string& source,
                                    const ConvexDecompositionSettings& settings = {});

/// `decomposeConvex` of a mesh file read with `loadMesh(path, scale)`, with one more cache
/// level: the file's bytes and scale name the pieces, so a cached file is not parsed again
/// (assimp takes most of a cached load of a vendor robot). `source` names it in messages.
ConvexDecomposition decomposeMeshFile(const std::string& path, const Eigen::Vector3d& scale,
                                      const std::string& source,
                                      const ConvexDecompositionSettings& settings = {});

}  // namespace fmp
