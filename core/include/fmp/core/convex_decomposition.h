// Concave robot link meshes as convex pieces: Bullet collides a robot mesh as a convex hull,
// which fills a gripper's gap between its fingers. A concave mesh is split into convex pieces
// (HACD, from Debian's libbullet-extras-dev), once per mesh: the pieces are cached on disk by
// the mesh's content hash and the settings, and the result is deterministic.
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
  int max_vertices_per_piece{64};  ///< vertices of each piece's hull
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
};

/// Splits a concave closed mesh into convex pieces whose union covers it; keeps the hull for a
/// nearly convex or open mesh (`source` names it in the warning). The same mesh and settings
/// give the same pieces, computed once and then read from the cache.
ConvexDecomposition decomposeConvex(const TriangleMesh& mesh, const std::string& source,
                                    const ConvexDecompositionSettings& settings = {});

}  // namespace fmp
