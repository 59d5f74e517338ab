// Object kinds of the spec vocabulary: their collision primitives, support surfaces and meshes.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "fmp/core/geometry.h"

namespace fmp::generator {

/// A rectangle objects can rest on and goals can hover over. Frame: centre of the rectangle,
/// z along the surface normal (up), x along the object's x (towards its back).
struct Surface {
  std::string name;  ///< "top", "level:K", "floor"
  Eigen::Isometry3d object_T_surface{Eigen::Isometry3d::Identity()};
  Eigen::Vector2d size_m{Eigen::Vector2d::Zero()};  ///< extent along surface x, y
  double headroom_m{1e9};  ///< free height above it (the next board), 1e9 when open
};

/// An object's geometry in its own frame (origin at the footprint centre on its bottom face,
/// z up, front towards −x).
struct ObjectGeometry {
  std::vector<Obstacle> parts;  ///< collision primitives, poses in the object frame
  /// Solids whose union makes the mesh, when they differ from `parts` (an open box is an outer
  /// box minus a cavity); empty: the parts themselves.
  std::vector<Obstacle> mesh_solids;
  std::vector<PlacedShape> cavities;  ///< volumes subtracted from the mesh (open boxes)
  std::vector<Surface> surfaces;
  Eigen::Vector3d min_corner{Eigen::Vector3d::Zero()};  ///< bounding box in the object frame
  Eigen::Vector3d max_corner{Eigen::Vector3d::Zero()};
};

/// An object's parameters by name (a kind's defaults filled in, NaN = required).
using ObjectParams = std::map<std::string, double>;
class KindBuilder;

/// One object kind of the spec vocabulary, in one place: the validator, the generator and the
/// LLM prompt read it, and a test compares it with the schema's `params_<kind>` entries.
struct KindInfo {
  std::string name;
  ObjectParams params;  ///< names and defaults (NaN = required)
  /// The surfaces it offers (scenes/README.md): "top", "level" (as level:K) and "floor".
  std::vector<std::string> surfaces;
  /// A flag the "top" surface needs (the bin's lid); "" when the top is always there.
  std::string top_needs;
  /// The parameter that counts its levels, what level:K indexes ("levels", or "rows" for a
  /// cubby); "" when it has none.
  std::string level_param;
  /// A parameter given as a distribution that each row (of `rows`) samples on its own, as
  /// `<name>_<row>` (the dresser's pull_out); "" when none.
  std::string per_row_param;
  /// Adds the kind's parts and surfaces for fully sampled parameters.
  void (*build)(KindBuilder& b){nullptr};
};

/// Every kind, in the schema's order.
const std::vector<KindInfo>& kindTable();
/// The kind named `name`; nullptr when there is none.
const KindInfo* findKind(const std::string& name);

/// Builds a kind from fully sampled parameters (defaults already filled). Throws fmp::Error
/// naming `where` for an unknown kind, a missing or non-positive parameter, or a layout that
/// does not fit (e.g. walls thicker than the box).
ObjectGeometry buildObject(const std::string& kind, const ObjectParams& params,
                           const std::string& where);

/// The surface mesh of an object: CGAL Surface_mesh union of its parts minus its cavities
/// (corefinement), triangulated. `report` receives "union", "difference" or "concatenated"
/// (when corefinement refused a step and the parts were kept as separate closed shells).
TriangleMesh objectMesh(const ObjectGeometry& object, std::string* report = nullptr);

/// True when the mesh is closed (every edge has two faces), checked with CGAL.
bool isClosedMesh(const TriangleMesh& mesh);

}  // namespace fmp::generator
