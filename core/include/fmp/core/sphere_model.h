// Fitting a conservative sphere model of a robot's collision geometry, and measuring its fit.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp {

/// How `fitSphereModel` covers each body.
struct SphereFitSettings {
  /// Most spheres per body (all its shapes together); >= 1.
  int max_per_body{16};
  /// Cylinders and capsules get spheres until the sphere radius is at most (1 + this) times the
  /// shape radius (or the body's budget is spent).
  double radial_excess{0.05};
  /// Mesh links (their convex hulls, as Bullet uses them) are covered through their triangles
  /// bisected until no edge is longer than this (m): spheres are fitted to the corners and grown
  /// until each triangle lies in one sphere, so the hull's surface is covered exactly. A body
  /// with a mesh is fitted as a whole: each shape's principal-axes grid covers and medial-axis
  /// covers (radius = depth + an excess of at least `radial_excess` times the hull's depth) of
  /// every size are scored by the volume they add outside the whole body, and `max_per_body` is
  /// shared among its shapes by dynamic programming (least added volume, a price per sphere).
  double mesh_sample_spacing_m{0.004};

  nlohmann::json toJson() const;
};

/// How well one body's spheres cover it (measured on samples independent of the fit).
struct BodySphereFit {
  int body{-1};
  std::string name;
  int spheres{0};
  int shapes{0};
  /// Largest distance (m) by which a check sample of the body's surface lies outside every
  /// sphere: 0 for a conservative model.
  double covering_error_m{0.0};
  /// Tolerance the fit itself guarantees: 0 (primitives and mesh hulls are covered exactly).
  double covering_tolerance_m{0.0};
  /// (volume of the union of spheres − volume of the body) / volume of the body, on a grid.
  double excess_volume{0.0};
  double max_radius_m{0.0};
};

struct SphereFitReport {
  std::vector<CollisionSphere> spheres;  ///< every body's spheres, bodies in model order
  std::vector<BodySphereFit> bodies;     ///< bodies with collision geometry
  SphereFitSettings settings;
  nlohmann::json toJson() const;  ///< settings + per-body figures (stored as "fit")
};

/// Fits spheres to every body with collision geometry. Cylinders, capsules, spheres and boxes
/// are covered analytically (every surface point inside a sphere, exactly); meshes through
/// their convex hull's bisected triangles (each inside one sphere, so exactly too). Deterministic:
/// the same model and settings give the same spheres. Throws fmp::Error for invalid settings.
SphereFitReport fitSphereModel(const RobotModel& robot, const SphereFitSettings& settings = {});

/// Measures given spheres against the robot's geometry (what `fitSphereModel` reports, for
/// spheres read from a config): `samples_per_body` surface samples per body, seeded.
std::vector<BodySphereFit> measureSphereFit(const RobotModel& robot,
                                            const std::vector<CollisionSphere>& spheres,
                                            int samples_per_body = 20000, uint64_t seed = 7);

/// `samples_per_body` points on the body's collision surface (meshes: on their convex hull), in
/// the body frame, area-weighted and seeded (for coverage tests and the fit report).
std::vector<Eigen::Vector3d> sampleBodySurface(const RobotModel& robot, int body,
                                               int samples_per_body, uint64_t seed);

/// The robot's spheres: those stored in its config when present, otherwise a fit with default
/// settings (deterministic), so every URDF works without a `--write` step. The fit is cached on
/// disk (`cacheFolder("spheres")`) by the content hash of the robot's URDF, collision geometry
/// and fit settings, so it is computed once per robot, not once per process or worker.
std::vector<CollisionSphere> robotSpheres(const RobotModel& robot);

/// Spheres read from a spherized URDF.
struct SpherizedUrdf {
  std::vector<CollisionSphere> spheres;  ///< on the robot's bodies, centres in the body frame
  int links{0};                          ///< links that carry spheres
  int ignored_shapes{0};                 ///< collision shapes other than spheres (skipped)
  std::string hash;                      ///< content hash of the file
};

/// Reads a spherized URDF (VAMP's and cuRobo's `*_spherized.urdf`: one `<collision>` with a
/// `<sphere radius>` per sphere per link, centred at its `<origin xyz>` in the link frame) as
/// the robot's sphere model: each sphere moves onto the body its link is fixed to. Throws
/// fmp::Error naming the file, line, link and value for a sphere on a link the robot does not
/// have, a radius that is not a positive number, or a file that is not a URDF.
SpherizedUrdf readSpherizedUrdf(const RobotModel& robot, const std::string& path);

}  // namespace fmp
