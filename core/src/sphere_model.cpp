// Sphere model fitting: analytic covers of primitives, sampled covers of convex hulls, fit figures.
#include "fmp/core/sphere_model.h"

#include <LinearMath/btConvexHullComputer.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <type_traits>
#include <variant>

#include "fmp/core/cache.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/log.h"
#include "fmp/core/rng.h"

namespace fmp {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A convex hull as triangles plus its face planes (outward normal n, offset d: n·x <= d inside).
struct Hull {
  std::vector<Eigen::Vector3d> points;    ///< the points it is the hull of
  std::vector<Eigen::Vector3d> vertices;  ///< input points (btConvexHullComputer's, snapped)
  std::vector<Eigen::Vector3i> triangles;
  std::vector<std::pair<Eigen::Vector3d, double>> planes;
};

Hull convexHull(const std::vector<Eigen::Vector3d>& points, const std::string& name) {
  std::vector<double> coords;
  coords.reserve(points.size() * 3);
  for (const Eigen::Vector3d& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  btConvexHullComputer computer;
  computer.compute(coords.data(), static_cast<int>(3 * sizeof(double)),
                   static_cast<int>(points.size()), 0, 0);
  Hull hull;
  hull.points = points;
  for (int i = 0; i < computer.vertices.size(); ++i) {
    // The computer works on quantized coordinates; its vertices are snapped back onto the
    // nearest input point, so the hull's corners are the mesh's own.
    const btVector3& v = computer.vertices[i];
    const Eigen::Vector3d q(v.x(), v.y(), v.z());
    const Eigen::Vector3d* nearest = &points.front();
    for (const Eigen::Vector3d& p : points) {
      if ((p - q).squaredNorm() < (*nearest - q).squaredNorm()) nearest = &p;
    }
    hull.vertices.push_back(*nearest);
  }
  for (int f = 0; f < computer.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const int a = first->getSourceVertex();
    const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace();
    int b = e->getSourceVertex();
    for (e = e->getNextEdgeOfFace(); e != first; e = e->getNextEdgeOfFace()) {
      const int c = e->getSourceVertex();
      hull.triangles.emplace_back(a, b, c);
      b = c;
    }
  }
  if (hull.triangles.empty())
    throw Error(name + ": the link mesh is degenerate (its convex hull has no faces)");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : hull.vertices) centroid += v;
  centroid /= static_cast<double>(hull.vertices.size());
  for (const Eigen::Vector3i& t : hull.triangles) {
    const Eigen::Vector3d& p0 = hull.vertices[static_cast<size_t>(t[0])];
    Eigen::Vector3d n = (hull.vertices[static_cast<size_t>(t[1])] - p0)
                            .cross(hull.vertices[static_cast<size_t>(t[2])] - p0);
    if (n.norm() < 1e-15) continue;
    n.normalize();
    if (n.dot(p0 - centroid) < 0) n = -n;
    // A sliver triangle's normal is ill-conditioned; the offset that makes the plane support
    // every vertex keeps each plane a true bound of the hull, whatever its normal.
    double d = -std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& v : hull.vertices) d = std::max(d, n.dot(v));
    hull.planes.emplace_back(n, d);
  }
  return hull;
}

/// One collision shape of a body, in the body frame.
struct BodyShape {
  Shape shape;
  Eigen::Isometry3d body_T_shape;
  Hull hull;  ///< meshes only, in the body frame
};

std::vector<BodyShape> bodyShapes(const RobotModel& robot, int body) {
  KinematicsData kin(robot);
  forwardKinematicsUnchecked(robot, kin, robot.neutralConfiguration());
  const Eigen::Isometry3d body_T_base = kin.base_T_link[static_cast<size_t>(body)].inverse();
  std::vector<BodyShape> out;
  for (size_t l = 0; l < robot.links().size(); ++l) {
    const Link& link = robot.links()[l];
    if (link.body != body) continue;
    const Eigen::Isometry3d body_T_link = body_T_base * kin.base_T_link[l];
    for (const PlacedShape& ps : link.collision) {
      BodyShape bs{ps.shape, body_T_link * ps.parent_T_shape, {}};
      if (const auto* mesh = std::get_if<Mesh>(&ps.shape)) {
        if (!mesh->mesh || mesh->mesh->vertices.empty())
          throw Error(link.name + ": collision mesh is empty");
        std::vector<Eigen::Vector3d> pts;
        for (const Eigen::Vector3d& v : mesh->mesh->vertices) pts.push_back(bs.body_T_shape * v);
        bs.hull = convexHull(pts, link.name + " (" + mesh->source + ")");
        bs.body_T_shape.setIdentity();  // the hull is already in the body frame
      }
      out.push_back(std::move(bs));
    }
  }
  return out;
}

// ---- analytic covers (shape frame) ----

struct LocalSphere {
  Eigen::Vector3d c;
  double r;
};

int naturalAxialCount(double radius, double length, double radial_excess) {
  const double h_max = radius * std::sqrt((1 + radial_excess) * (1 + radial_excess) - 1);
  return std::max(1, static_cast<int>(std::ceil(length / (2 * h_max) - 1e-9)));
}

/// n spheres on the axis, each covering a slab of height L/n of a cylinder of radius r.
void coverCylinder(double r, double length, int n, std::vector<LocalSphere>& out) {
  const double h = length / (2.0 * n);
  const double radius = std::sqrt(r * r + h * h);
  for (int i = 0; i < n; ++i)
    out.push_back({Eigen::Vector3d(0, 0, -length / 2 + h * (2 * i + 1)), radius});
}

/// A capsule: `axial` spheres along its cylinder (none when it is a sphere) and one per end cap.
void coverCapsule(const Capsule& c, int axial, std::vector<LocalSphere>& out) {
  if (c.length_m > 0) coverCylinder(c.radius_m, c.length_m, axial, out);
  out.push_back({Eigen::Vector3d(0, 0, -c.length_m / 2), c.radius_m});
  if (c.length_m > 0) out.push_back({Eigen::Vector3d(0, 0, c.length_m / 2), c.radius_m});
}

/// Cell counts for a box of `size` with at most `budget` cells, cells as cube-like as possible.
Eigen::Vector3i cellCounts(const Eigen::Vector3d& size, int budget) {
  double edge = std::max(size.minCoeff(), 1e-6);
  for (int guard = 0; guard < 200; ++guard) {
    Eigen::Vector3i n;
    for (int k = 0; k < 3; ++k)
      n[k] = std::max(1, static_cast<int>(std::ceil(size[k] / edge - 1e-9)));
    if (n.prod() <= std::max(1, budget)) return n;
    edge *= 1.1;
  }
  return Eigen::Vector3i::Ones();
}

/// Circumscribed spheres of the surface cells of a box (interior cells hold no surface).
void coverBox(const Eigen::Vector3d& size, int budget, std::vector<LocalSphere>& out) {
  // Surface cells of an n-grid: n³ − (n−2)³ per axis product; grow the grid within the budget.
  Eigen::Vector3i n = cellCounts(size, budget);
  const Eigen::Vector3d cell = size.cwiseQuotient(n.cast<double>());
  const double radius = 0.5 * cell.norm();
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      for (int k = 0; k < n[2]; ++k) {
        const bool surface =
            i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1;
        if (!surface) continue;
        const Eigen::Vector3d c =
            -size / 2 + cell.cwiseProduct(Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5));
        out.push_back({c, radius});
      }
    }
  }
}

int naturalCount(const BodyShape& s, const SphereFitSettings& settings) {
  if (const auto* c = std::get_if<Cylinder>(&s.shape))
    return naturalAxialCount(c->radius_m, c->length_m, settings.radial_excess);
  if (const auto* c = std::get_if<Capsule>(&s.shape)) {
    return c->length_m > 0 ? naturalAxialCount(c->radius_m, c->length_m, settings.radial_excess) + 2
                           : 1;
  }
  if (std::get_if<Sphere>(&s.shape)) return 1;
  return settings.max_per_body;  // boxes and meshes take what they are given
}

// ---- sampled cover of a convex hull (body frame) ----

void bisectTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    double spacing, std::vector<Eigen::Vector3d>& out, int depth = 0) {
  const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
  if (std::max({ab, bc, ca}) <= spacing || depth > 40) {
    out.push_back(a);
    out.push_back(b);
    out.push_back(c);
    return;
  }
  if (ab >= bc && ab >= ca) {
    const Eigen::Vector3d m = 0.5 * (a + b);
    bisectTriangle(a, m, c, spacing, out, depth + 1);
    bisectTriangle(m, b, c, spacing, out, depth + 1);
  } else if (bc >= ca) {
    const Eigen::Vector3d m = 0.5 * (b + c);
    bisectTriangle(a, b, m, spacing, out, depth + 1);
    bisectTriangle(a, m, c, spacing, out, depth + 1);
  } else {
    const Eigen::Vector3d m = 0.5 * (c + a);
    bisectTriangle(a, b, m, spacing, out, depth + 1);
    bisectTriangle(m, b, c, spacing, out, depth + 1);
  }
}

/// The hull's triangles bisected until no edge is longer than `spacing`, three corners each.
std::vector<Eigen::Vector3d> hullTriangles(const Hull& hull, double spacing) {
  std::vector<Eigen::Vector3d> corners;
  for (const Eigen::Vector3i& t : hull.triangles) {
    bisectTriangle(hull.vertices[static_cast<size_t>(t[0])],
                   hull.vertices[static_cast<size_t>(t[1])],
                   hull.vertices[static_cast<size_t>(t[2])], spacing, corners);
  }
  return corners;
}

/// The distinct corners of the bisected triangles, sorted.
std::vector<Eigen::Vector3d> hullSamples(std::vector<Eigen::Vector3d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  return pts;
}

/// Makes the spheres cover every bisected triangle exactly: a sphere holding a triangle's three
/// corners holds the triangle (a ball is convex), so where no sphere holds all three, the one
/// that needs to grow least grows to them. The hull's surface is then inside the spheres with
/// no sampling tolerance.
void coverTriangles(const std::vector<Eigen::Vector3d>& corners,
                    std::vector<LocalSphere>& spheres) {
  constexpr double kPad_m = 1e-9;  // rounding of the distances below
  for (size_t t = 0; t + 2 < corners.size(); t += 3) {
    size_t best = 0;
    double best_growth = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < spheres.size(); ++k) {
      double reach = 0;
      for (size_t j = t; j < t + 3; ++j)
        reach = std::max(reach, (corners[j] - spheres[k].c).norm() + kPad_m);
      const double growth = reach - spheres[k].r;
      if (growth <= 0) {
        best_growth = 0;
        break;
      }
      if (growth < best_growth) {
        best_growth = growth;
        best = k;
      }
    }
    if (best_growth > 0) spheres[best].r += best_growth;
  }
}

using Faces = std::vector<std::pair<Eigen::Vector3d, double>>;

/// The hull's faces once each (its planes come one per triangle of a fanned polygon).
Faces distinctFaces(const Hull& hull) {
  Faces faces;
  for (const auto& plane : hull.planes) {
    const bool seen = std::any_of(faces.begin(), faces.end(), [&](const auto& f) {
      return f.first.dot(plane.first) > 1 - 1e-12 && std::abs(f.second - plane.second) < 1e-12;
    });
    if (!seen) faces.push_back(plane);
  }
  return faces;
}

/// What the sphere adds outside the hull, estimated as the caps it pushes through the hull's
/// face planes (m³): a cap of height h of a sphere of radius r has volume πh²(3r − h)/3. Caps
/// through several faces near an edge are counted once per face.
double protrusion(const Faces& faces, const Eigen::Vector3d& c, double r) {
  double volume = 0.0;
  for (const auto& [n, d] : faces) {
    const double h = std::min(2 * r, r + n.dot(c) - d);
    if (h > 0) volume += kPi * h * h * (3 * r - h) / 3;
  }
  return volume;
}

/// One grid cover of a hull's samples: one sphere per non-empty cell of a grid of the samples'
/// principal-axes box, centred on the cell's samples and reaching the farthest of them, with the
/// volume its spheres push through the hull's faces.
struct GridCover {
  std::vector<LocalSphere> spheres;
  double protrusion{0};
};

/// Every grid of the samples' principal-axes box whose non-empty cells fit the budget, in a fixed
/// order (`coverTriangles` then closes the gaps between samples).
std::vector<GridCover> gridCovers(const std::vector<Eigen::Vector3d>& pts, const Faces& faces,
                                  int budget) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Matrix3d axes = eig.eigenvectors();
  for (int k = 0; k < 3; ++k) {  // a fixed sign per axis, for determinism across Eigen versions
    const Eigen::Index big = [&] {
      Eigen::Index i;
      axes.col(k).cwiseAbs().maxCoeff(&i);
      return i;
    }();
    if (axes(big, k) < 0) axes.col(k) = -axes.col(k);
  }
  std::vector<Eigen::Vector3d> local(pts.size());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < pts.size(); ++i) {
    local[i] = axes.transpose() * (pts[i] - mean);
    lo = lo.cwiseMin(local[i]);
    hi = hi.cwiseMax(local[i]);
  }
  const Eigen::Vector3d size = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-6));
  std::vector<GridCover> out;
  const int max_cells = 4 * std::max(1, budget);
  for (int n0 = 1; n0 <= max_cells; ++n0) {
    for (int n1 = 1; n0 * n1 <= max_cells; ++n1) {
      for (int n2 = 1; n0 * n1 * n2 <= max_cells; ++n2) {
        const Eigen::Vector3i n(n0, n1, n2);
        std::map<int, std::vector<size_t>> members;
        for (size_t i = 0; i < local.size(); ++i) {
          Eigen::Vector3i idx;
          for (int k = 0; k < 3; ++k) {
            idx[k] =
                std::clamp(static_cast<int>((local[i][k] - lo[k]) / size[k] * n[k]), 0, n[k] - 1);
          }
          members[(idx[0] * n[1] + idx[1]) * n[2] + idx[2]].push_back(i);
          if (static_cast<int>(members.size()) > budget) break;
        }
        if (static_cast<int>(members.size()) > budget) continue;
        GridCover cover;
        for (const auto& [key, ids] : members) {
          Eigen::Vector3d mlo = Eigen::Vector3d::Constant(1e300), mhi = -mlo;
          for (size_t i : ids) {
            mlo = mlo.cwiseMin(local[i]);
            mhi = mhi.cwiseMax(local[i]);
          }
          const Eigen::Vector3d c = mean + axes * (0.5 * (mlo + mhi));
          double r = 0;
          for (size_t i : ids) r = std::max(r, (pts[i] - c).norm());
          cover.spheres.push_back({c, r});
          cover.protrusion += protrusion(faces, c, r);
        }
        out.push_back(std::move(cover));
      }
    }
  }
  return out;
}

/// Distance (m) from a point inside to the nearest of the given face planes: min of d − n·c.
double depthInside(const Faces& faces, const Eigen::Vector3d& c) {
  double depth = std::numeric_limits<double>::infinity();
  for (const auto& [n, d] : faces) depth = std::min(depth, d - n.dot(c));
  return depth;
}

/// The first sample in each cube of a grid, the cubes grown until at most `most` remain; `pts`
/// is sorted, so the choice is deterministic.
std::vector<Eigen::Vector3d> thinSamples(const std::vector<Eigen::Vector3d>& pts, double cell,
                                         size_t most) {
  for (;; cell *= 1.2) {
    std::set<std::array<int64_t, 3>> seen;
    std::vector<Eigen::Vector3d> out;
    for (const Eigen::Vector3d& p : pts) {
      const std::array<int64_t, 3> key{static_cast<int64_t>(std::floor(p.x() / cell)),
                                       static_cast<int64_t>(std::floor(p.y() / cell)),
                                       static_cast<int64_t>(std::floor(p.z() / cell))};
      if (seen.insert(key).second) out.push_back(p);
    }
    if (out.size() <= most) return out;
  }
}

/// A hull seen as a link: its long axis (the samples' principal axis), the faces along it (the
/// sides: normals within about 14° of perpendicular to the axis; chamfers and caps are ends) and
/// the hull's extent along it. Depth is measured to the sides, so a sphere near an end is as wide
/// as the link there, as the cylinder cover's end spheres are.
struct LinkFrame {
  Eigen::Vector3d axis;
  Faces sides;
  double lo{0}, hi{0};
};

LinkFrame linkFrame(const std::vector<Eigen::Vector3d>& pts, const Faces& faces) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : pts) cov += (p - mean) * (p - mean).transpose();
  LinkFrame frame;
  frame.axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
  Eigen::Index big;  // a fixed sign, for determinism across Eigen versions
  frame.axis.cwiseAbs().maxCoeff(&big);
  if (frame.axis[big] < 0) frame.axis = -frame.axis;
  for (const auto& face : faces) {
    if (std::abs(face.first.dot(frame.axis)) < 0.25) frame.sides.push_back(face);
  }
  if (frame.sides.empty()) frame.sides = faces;
  frame.lo = std::numeric_limits<double>::infinity();
  frame.hi = -frame.lo;
  for (const Eigen::Vector3d& p : pts) {
    frame.lo = std::min(frame.lo, frame.axis.dot(p));
    frame.hi = std::max(frame.hi, frame.axis.dot(p));
  }
  return frame;
}

/// Centres of maximal balls between the sides (points of the medial axis of the link's cross
/// sections): for each sample on a side, the ball tangent to its face there, grown inward until
/// it touches another side (the shrinking-ball construction, exact for a polytope); plus an
/// interior grid. Only centres inside the hull are kept.
std::vector<Eigen::Vector3d> medialCandidates(const Faces& faces, const LinkFrame& frame,
                                              const std::vector<Eigen::Vector3d>& samples,
                                              double step) {
  constexpr size_t kMostBallCentres = 400;
  std::vector<Eigen::Vector3d> out;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const Eigen::Vector3d& p : samples) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    size_t own = 0;  // the side the sample lies on: the plane it is nearest to
    for (size_t f = 1; f < frame.sides.size(); ++f) {
      if (frame.sides[f].first.dot(p) - frame.sides[f].second >
          frame.sides[own].first.dot(p) - frame.sides[own].second)
        own = f;
    }
    if (frame.sides[own].first.dot(p) - frame.sides[own].second < -1e-9) continue;  // an end
    const Eigen::Vector3d& n = frame.sides[own].first;
    double t = std::numeric_limits<double>::infinity();
    for (size_t f = 0; f < frame.sides.size(); ++f) {
      const double closing = 1 - frame.sides[f].first.dot(n);
      if (f != own && closing > 1e-9)
        t = std::min(t, (frame.sides[f].second - frame.sides[f].first.dot(p)) / closing);
    }
    if (t > 0 && std::isfinite(t)) out.push_back(p - t * n);
  }
  out = thinSamples(out, step, kMostBallCentres);
  // The deepest point of each cross section, every `step` along the axis (pattern search on the
  // depth, a concave function, within the section's plane).
  const Eigen::Vector3d u = frame.axis.unitOrthogonal(), v = frame.axis.cross(u);
  const std::array<Eigen::Vector3d, 4> moves{u, -u, v, -v};
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : samples) start += p;
  start /= static_cast<double>(samples.size());
  const double width = (hi - lo).norm();
  for (double along = frame.lo + step / 2; along < frame.hi; along += step) {
    Eigen::Vector3d c = start + (along - frame.axis.dot(start)) * frame.axis;
    double best = depthInside(frame.sides, c);
    for (double h = width / 4; h > 1e-5; h /= 2) {
      for (bool moved = true; moved;) {
        moved = false;
        for (const Eigen::Vector3d& d : moves) {
          const double t = depthInside(frame.sides, c + h * d);
          if (t > best) {
            best = t;
            c += h * d;
            moved = true;
          }
        }
      }
    }
    out.push_back(c);
  }
  constexpr int kGrid = 8;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      for (int k = 0; k < kGrid; ++k) {
        out.push_back(lo + (hi - lo).cwiseProduct(Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5) /
                                                  static_cast<double>(kGrid)));
      }
    }
  }
  out.erase(std::remove_if(out.begin(), out.end(),
                           [&](const Eigen::Vector3d& c) { return depthInside(faces, c) <= 0; }),
            out.end());
  return out;
}

/// One mesh shape ready for medial covers: its samples, the thinned set the greedy cover works
/// on (in axis order), the candidate centres with their depths, and per candidate the thinned
/// samples it reaches, by how far beyond its depth (up to `ceiling`).
struct MedialShape {
  std::vector<Eigen::Vector3d> corners;  ///< of the bisected triangles
  Faces faces;
  LinkFrame frame;
  std::vector<Eigen::Vector3d> samples, centres;
  std::vector<double> depth;
  double floor{0}, ceiling{0};
  std::vector<std::vector<std::pair<float, uint32_t>>> reach;
  size_t words{0};
};

MedialShape medialShape(std::vector<Eigen::Vector3d> corners,
                        const std::vector<Eigen::Vector3d>& pts, Faces faces, double radial_excess,
                        double spacing) {
  constexpr size_t kGreedySamples = 1200;
  MedialShape m;
  m.frame = linkFrame(pts, faces);
  m.samples = thinSamples(pts, spacing, kGreedySamples);
  std::stable_sort(m.samples.begin(), m.samples.end(),
                   [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
                     return m.frame.axis.dot(a) < m.frame.axis.dot(b);
                   });
  m.centres = medialCandidates(faces, m.frame, m.samples, spacing / 2);
  double deepest = 0;
  for (const Eigen::Vector3d& c : m.centres) {
    m.depth.push_back(depthInside(m.frame.sides, c));
    deepest = std::max(deepest, m.depth.back());
  }
  m.floor = radial_excess * deepest;
  m.ceiling = 2 * deepest + spacing;
  m.reach.resize(m.centres.size());
  for (size_t c = 0; c < m.centres.size(); ++c) {
    for (size_t s = 0; s < m.samples.size(); ++s) {
      const double excess = (m.samples[s] - m.centres[c]).norm() - m.depth[c];
      if (excess <= m.ceiling)
        m.reach[c].emplace_back(static_cast<float>(excess), static_cast<uint32_t>(s));
    }
    std::sort(m.reach[c].begin(), m.reach[c].end());
  }
  m.words = (m.samples.size() + 63) / 64;
  m.corners = std::move(corners);
  m.faces = std::move(faces);
  return m;
}

/// The candidates a greedy cover of the thinned samples with excess δ picks (spheres of radius
/// depth + δ); empty when it needs more than `budget`. Two greedy rules, the smaller cover kept:
/// most uncovered samples first (ties by least protrusion through the sides), and a sweep along
/// the axis (of the candidates over the lowest uncovered sample, the one that leaves the lowest
/// uncovered sample farthest along), which tiles a long hull as the cylinder cover does.
std::vector<size_t> medialGreedy(const MedialShape& m, double delta, int budget) {
  const size_t count = m.centres.size(), words = m.words;
  std::vector<uint64_t> covers(count * words, 0);
  std::vector<double> cost(count);
  for (size_t c = 0; c < count; ++c) {
    for (const auto& [excess, s] : m.reach[c]) {
      if (excess > delta) break;
      covers[c * words + s / 64] |= uint64_t{1} << (s % 64);
    }
    cost[c] = protrusion(m.frame.sides, m.centres[c], m.depth[c] + delta);
  }
  auto run = [&](bool sweep) {
    std::vector<uint64_t> uncovered(words, ~uint64_t{0});
    if (m.samples.size() % 64) uncovered.back() = (uint64_t{1} << (m.samples.size() % 64)) - 1;
    // The first sample (in axis order) still uncovered once candidate c is added (none: count).
    auto front = [&](size_t c, size_t from) {
      for (size_t w = from; w < words; ++w) {
        const uint64_t left = uncovered[w] & ~(c < count ? covers[c * words + w] : 0);
        if (left) return 64 * w + static_cast<size_t>(__builtin_ctzll(left));
      }
      return m.samples.size();
    };
    std::vector<size_t> picks;
    for (size_t first = front(count, 0); first < m.samples.size();) {
      if (static_cast<int>(picks.size()) == budget) return std::vector<size_t>{};
      const size_t from = first / 64;
      const uint64_t bit = uint64_t{1} << (first % 64);
      size_t best = count, best_gain = 0, best_front = 0;
      for (size_t c = 0; c < count; ++c) {
        if (sweep && !(covers[c * words + from] & bit)) continue;
        size_t gain = 0;
        for (size_t w = from; w < words; ++w)
          gain += static_cast<size_t>(__builtin_popcountll(covers[c * words + w] & uncovered[w]));
        const size_t reached = sweep ? front(c, from) : 0;
        if (reached > best_front ||
            (reached == best_front &&
             (gain > best_gain || (gain == best_gain && gain > 0 && cost[c] < cost[best])))) {
          best = c;
          best_gain = gain;
          best_front = reached;
        }
      }
      if (best_gain == 0) return std::vector<size_t>{};
      for (size_t w = from; w < words; ++w) uncovered[w] &= ~covers[best * words + w];
      picks.push_back(best);
      first = front(count, from);
    }
    return picks;
  };
  std::vector<size_t> most = run(false), swept = run(true);
  if (most.empty() || (!swept.empty() && swept.size() < most.size())) return swept;
  return most;
}

/// The picked spheres, grown where needed so that they hold every bisected triangle of the hull
/// (the greedy cover saw only the thinned samples).
std::vector<LocalSphere> medialSpheres(const MedialShape& m, const std::vector<size_t>& picks,
                                       double delta) {
  std::vector<LocalSphere> out;
  for (size_t c : picks) out.push_back({m.centres[c], m.depth[c] + delta});
  coverTriangles(m.corners, out);
  return out;
}

// ---- surface samples and inside tests (for the report) ----

double shapeArea(const BodyShape& s) {
  if (const auto* b = std::get_if<Box>(&s.shape)) {
    const Eigen::Vector3d& z = b->size_m;
    return 2 * (z.x() * z.y() + z.y() * z.z() + z.z() * z.x());
  }
  if (const auto* c = std::get_if<Cylinder>(&s.shape))
    return 2 * kPi * c->radius_m * (c->radius_m + c->length_m);
  if (const auto* c = std::get_if<Sphere>(&s.shape)) return 4 * kPi * c->radius_m * c->radius_m;
  if (const auto* c = std::get_if<Capsule>(&s.shape))
    return 2 * kPi * c->radius_m * (2 * c->radius_m + c->length_m);
  double a = 0;
  for (const Eigen::Vector3i& t : s.hull.triangles) {
    a += 0.5 *
         (s.hull.vertices[static_cast<size_t>(t[1])] - s.hull.vertices[static_cast<size_t>(t[0])])
             .cross(s.hull.vertices[static_cast<size_t>(t[2])] -
                    s.hull.vertices[static_cast<size_t>(t[0])])
             .norm();
  }
  return a;
}

Eigen::Vector3d unitVector(Rng& rng) {
  const double z = 2 * uniform01(rng) - 1, phi = 2 * kPi * uniform01(rng);
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  return {s * std::cos(phi), s * std::sin(phi), z};
}

Eigen::Vector3d discPoint(double r, Rng& rng) {
  const double rho = r * std::sqrt(uniform01(rng)), phi = 2 * kPi * uniform01(rng);
  return {rho * std::cos(phi), rho * std::sin(phi), 0};
}

/// One area-uniform point on the shape's surface, in the body frame.
Eigen::Vector3d samplePoint(const BodyShape& s, Rng& rng) {
  Eigen::Vector3d p;
  if (const auto* b = std::get_if<Box>(&s.shape)) {
    const Eigen::Vector3d h = b->size_m / 2;
    const double areas[3] = {h.y() * h.z(), h.x() * h.z(), h.x() * h.y()};
    double pick = uniform01(rng) * (areas[0] + areas[1] + areas[2]);
    int axis = 0;
    while (axis < 2 && pick >= areas[axis]) pick -= areas[axis++];
    for (int k = 0; k < 3; ++k) p[k] = (2 * uniform01(rng) - 1) * h[k];
    p[axis] = uniform01(rng) < 0.5 ? -h[axis] : h[axis];
  } else if (const auto* c = std::get_if<Cylinder>(&s.shape)) {
    const double side = 2 * kPi * c->radius_m * c->length_m, cap = kPi * c->radius_m * c->radius_m;
    const double pick = uniform01(rng) * (side + 2 * cap);
    if (pick < side) {
      const double phi = 2 * kPi * uniform01(rng);
      p = {c->radius_m * std::cos(phi), c->radius_m * std::sin(phi),
           (uniform01(rng) - 0.5) * c->length_m};
    } else {
      p = discPoint(c->radius_m, rng);
      p.z() = pick < side + cap ? -c->length_m / 2 : c->length_m / 2;
    }
  } else if (const auto* c = std::get_if<Sphere>(&s.shape)) {
    p = c->radius_m * unitVector(rng);
  } else if (const auto* c = std::get_if<Capsule>(&s.shape)) {
    const double side = 2 * kPi * c->radius_m * c->length_m,
                 caps = 4 * kPi * c->radius_m * c->radius_m;
    if (uniform01(rng) * (side + caps) < side) {
      const double phi = 2 * kPi * uniform01(rng);
      p = {c->radius_m * std::cos(phi), c->radius_m * std::sin(phi),
           (uniform01(rng) - 0.5) * c->length_m};
    } else {
      p = c->radius_m * unitVector(rng);
      p.z() += p.z() < 0 ? -c->length_m / 2 : c->length_m / 2;
    }
  } else {
    // Pick a triangle by area (linear scan: the report is not a hot loop), then a point in it.
    double total = 0;
    std::vector<double> cum;
    for (const Eigen::Vector3i& t : s.hull.triangles) {
      total +=
          (s.hull.vertices[static_cast<size_t>(t[1])] - s.hull.vertices[static_cast<size_t>(t[0])])
              .cross(s.hull.vertices[static_cast<size_t>(t[2])] -
                     s.hull.vertices[static_cast<size_t>(t[0])])
              .norm();
      cum.push_back(total);
    }
    const size_t i = static_cast<size_t>(
        std::lower_bound(cum.begin(), cum.end(), uniform01(rng) * total) - cum.begin());
    const Eigen::Vector3i& t = s.hull.triangles[std::min(i, cum.size() - 1)];
    double u = uniform01(rng), v = uniform01(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Eigen::Vector3d& a = s.hull.vertices[static_cast<size_t>(t[0])];
    return a + u * (s.hull.vertices[static_cast<size_t>(t[1])] - a) +
           v * (s.hull.vertices[static_cast<size_t>(t[2])] - a);
  }
  return s.body_T_shape * p;
}

bool insideShape(const BodyShape& s, const Eigen::Vector3d& p_body) {
  if (std::get_if<Mesh>(&s.shape)) {
    for (const auto& [n, d] : s.hull.planes) {
      if (n.dot(p_body) > d) return false;
    }
    return true;
  }
  const Eigen::Vector3d p = s.body_T_shape.inverse() * p_body;
  if (const auto* b = std::get_if<Box>(&s.shape))
    return (p.cwiseAbs() - b->size_m / 2).maxCoeff() <= 0;
  if (const auto* c = std::get_if<Cylinder>(&s.shape))
    return p.head<2>().norm() <= c->radius_m && std::abs(p.z()) <= c->length_m / 2;
  if (const auto* c = std::get_if<Sphere>(&s.shape)) return p.norm() <= c->radius_m;
  const auto& cap = std::get<Capsule>(s.shape);
  const double z = std::clamp(p.z(), -cap.length_m / 2, cap.length_m / 2);
  return (p - Eigen::Vector3d(0, 0, z)).norm() <= cap.radius_m;
}

BodySphereFit measureBody(const RobotModel& robot, int body, const std::vector<BodyShape>& shapes,
                          const std::vector<CollisionSphere>& spheres, int samples, uint64_t seed) {
  BodySphereFit fit;
  fit.body = body;
  fit.name = robot.links()[static_cast<size_t>(body)].name;
  fit.shapes = static_cast<int>(shapes.size());
  std::vector<const CollisionSphere*> mine;
  for (const CollisionSphere& s : spheres) {
    if (s.body == body) {
      mine.push_back(&s);
      fit.max_radius_m = std::max(fit.max_radius_m, s.radius_m);
    }
  }
  fit.spheres = static_cast<int>(mine.size());
  auto outside = [&](const Eigen::Vector3d& p) {
    double best = 1e300;
    for (const CollisionSphere* s : mine)
      best = std::min(best, (p - s->center_body).norm() - s->radius_m);
    return best;
  };
  for (const Eigen::Vector3d& p : sampleBodySurface(robot, body, samples, seed)) {
    fit.covering_error_m = std::max(fit.covering_error_m, outside(p));
  }
  if (mine.empty()) return fit;
  // Excess volume on a 40³ grid over the spheres' bounding box.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const CollisionSphere* s : mine) {
    lo = lo.cwiseMin(Eigen::Vector3d(s->center_body.array() - s->radius_m));
    hi = hi.cwiseMax(Eigen::Vector3d(s->center_body.array() + s->radius_m));
  }
  constexpr int kGrid = 40;
  long in_body = 0, sphere_only = 0;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      for (int k = 0; k < kGrid; ++k) {
        const Eigen::Vector3d p =
            lo + (hi - lo).cwiseProduct(Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5) / kGrid);
        bool body_hit = false;
        for (const BodyShape& s : shapes) body_hit = body_hit || insideShape(s, p);
        if (body_hit) {
          ++in_body;
        } else if (outside(p) <= 0) {
          ++sphere_only;
        }
      }
    }
  }
  fit.excess_volume =
      in_body > 0 ? static_cast<double>(sphere_only) / static_cast<double>(in_body) : 0.0;
  return fit;
}

// ---- bodies with meshes ----

/// The space around a body that none of its shapes fills, as cells of a grid over a box (body
/// frame): what a body's spheres add there is what can make false collisions.
class OutsideBody {
 public:
  OutsideBody(const std::vector<BodyShape>& shapes, const Eigen::Vector3d& lo,
              const Eigen::Vector3d& hi)
      : lo_(lo) {
    constexpr double kMostCells = 6e5;
    const Eigen::Vector3d size = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-6));
    cell_ = std::max(0.002, std::cbrt(size.prod() / kMostCells));
    for (int k = 0; k < 3; ++k) n_[k] = std::max(1, static_cast<int>(std::ceil(size[k] / cell_)));
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds;  // each shape's box
    for (const BodyShape& s : shapes) {
      Eigen::Vector3d slo = Eigen::Vector3d::Constant(1e300), shi = -slo;
      auto add = [&](const Eigen::Vector3d& p) {
        slo = slo.cwiseMin(p);
        shi = shi.cwiseMax(p);
      };
      if (std::get_if<Mesh>(&s.shape)) {
        for (const Eigen::Vector3d& v : s.hull.vertices) add(v);
      } else {
        Eigen::Vector3d half = Eigen::Vector3d::Zero();
        if (const auto* b = std::get_if<Box>(&s.shape)) half = b->size_m / 2;
        if (const auto* c = std::get_if<Cylinder>(&s.shape))
          half = Eigen::Vector3d(c->radius_m, c->radius_m, c->length_m / 2);
        if (const auto* c = std::get_if<Sphere>(&s.shape)) half.setConstant(c->radius_m);
        if (const auto* c = std::get_if<Capsule>(&s.shape))
          half = Eigen::Vector3d(c->radius_m, c->radius_m, c->length_m / 2 + c->radius_m);
        for (int corner = 0; corner < 8; ++corner) {
          const Eigen::Vector3d sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
          add(s.body_T_shape * half.cwiseProduct(sign));
        }
      }
      bounds.emplace_back(slo, shi);
    }
    outside_.assign(static_cast<size_t>(n_.prod()), 1);
    stamp_.assign(outside_.size(), 0);
    for (int i = 0; i < n_[0]; ++i) {
      for (int j = 0; j < n_[1]; ++j) {
        for (int k = 0; k < n_[2]; ++k) {
          const Eigen::Vector3d p = centre(i, j, k);
          for (size_t s = 0; s < shapes.size(); ++s) {
            if ((p.array() < bounds[s].first.array()).any() ||
                (p.array() > bounds[s].second.array()).any())
              continue;
            if (insideShape(shapes[s], p)) {
              outside_[index(i, j, k)] = 0;
              break;
            }
          }
        }
      }
    }
  }

  /// Volume (m³) of the grid's cells inside the body.
  double bodyVolume() const {
    const long inside = std::count(outside_.begin(), outside_.end(), uint8_t{0});
    return static_cast<double>(inside) * cell_ * cell_ * cell_;
  }

  /// Volume (m³) of the spheres' union (body frame) outside every shape of the body.
  double added(const std::vector<Eigen::Vector3d>& centres, const std::vector<double>& radii) {
    ++epoch_;
    long count = 0;
    for (size_t s = 0; s < centres.size(); ++s) {
      const Eigen::Vector3d& c = centres[s];
      const double r2 = radii[s] * radii[s];
      Eigen::Vector3i from, to;
      for (int k = 0; k < 3; ++k) {
        from[k] = std::max(0, static_cast<int>(std::floor((c[k] - radii[s] - lo_[k]) / cell_)));
        to[k] =
            std::min(n_[k] - 1, static_cast<int>(std::floor((c[k] + radii[s] - lo_[k]) / cell_)));
      }
      for (int i = from[0]; i <= to[0]; ++i) {
        for (int j = from[1]; j <= to[1]; ++j) {
          for (int k = from[2]; k <= to[2]; ++k) {
            const size_t at = index(i, j, k);
            if (stamp_[at] == epoch_ || (centre(i, j, k) - c).squaredNorm() > r2) continue;
            stamp_[at] = epoch_;
            count += outside_[at];
          }
        }
      }
    }
    return static_cast<double>(count) * cell_ * cell_ * cell_;
  }

 private:
  Eigen::Vector3d centre(int i, int j, int k) const {
    return lo_ + cell_ * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
  }
  size_t index(int i, int j, int k) const {
    return (static_cast<size_t>(i) * static_cast<size_t>(n_[1]) + static_cast<size_t>(j)) *
               static_cast<size_t>(n_[2]) +
           static_cast<size_t>(k);
  }

  Eigen::Vector3d lo_;
  double cell_{0};
  Eigen::Vector3i n_;
  std::vector<uint8_t> outside_;
  std::vector<uint32_t> stamp_;
  uint32_t epoch_{0};
};

/// Covers of one shape of a mesh body, of every size up to the budget (shape frame).
std::vector<std::vector<LocalSphere>> shapeCovers(const BodyShape& s,
                                                  const SphereFitSettings& settings, int budget) {
  std::vector<std::vector<LocalSphere>> out;
  if (const auto* c = std::get_if<Cylinder>(&s.shape)) {
    for (int n = 1; n <= budget; ++n)
      coverCylinder(c->radius_m, c->length_m, n, out.emplace_back());
  } else if (const auto* c = std::get_if<Capsule>(&s.shape)) {
    for (int n = 1; n <= std::max(1, budget - 2); ++n) coverCapsule(*c, n, out.emplace_back());
  } else if (const auto* c = std::get_if<Sphere>(&s.shape)) {
    out.push_back({{Eigen::Vector3d::Zero(), c->radius_m}});
  } else if (const auto* b = std::get_if<Box>(&s.shape)) {
    for (int n = 1; n <= budget; ++n) coverBox(b->size_m, n, out.emplace_back());
  } else {
    // Meshes: the grid covers (the few that protrude least of each size) and medial covers over
    // a ladder of excesses, each grown to hold every bisected triangle of the hull.
    std::vector<Eigen::Vector3d> corners = hullTriangles(s.hull, settings.mesh_sample_spacing_m);
    const std::vector<Eigen::Vector3d> pts = hullSamples(corners);
    for (const Eigen::Vector3d& p : s.hull.points) corners.insert(corners.end(), {p, p, p});
    Faces faces = distinctFaces(s.hull);
    std::vector<GridCover> grids = gridCovers(pts, faces, budget);
    std::stable_sort(grids.begin(), grids.end(), [](const GridCover& a, const GridCover& b) {
      return a.spheres.size() != b.spheres.size() ? a.spheres.size() < b.spheres.size()
                                                  : a.protrusion < b.protrusion;
    });
    constexpr int kGridsPerSize = 3;
    for (size_t i = 0, kept = 0; i < grids.size(); ++i) {
      kept = i > 0 && grids[i].spheres.size() == grids[i - 1].spheres.size() ? kept + 1 : 0;
      if (kept >= kGridsPerSize) continue;
      coverTriangles(corners, grids[i].spheres);
      out.push_back(std::move(grids[i].spheres));
    }
    const MedialShape m = medialShape(std::move(corners), pts, std::move(faces),
                                      settings.radial_excess, settings.mesh_sample_spacing_m);
    constexpr int kExcesses = 12;
    for (int e = 0; e < kExcesses; ++e) {
      const double delta = m.floor * std::pow(m.ceiling / std::max(m.floor, 1e-9),
                                              static_cast<double>(e) / (kExcesses - 1));
      const std::vector<size_t> picks = medialGreedy(m, delta, budget);
      if (!picks.empty()) out.push_back(medialSpheres(m, picks, delta));
    }
  }
  return out;
}

/// Spheres for a body with a mesh (a forearm hull; a gripper's flange, palm and fingers on one
/// link): every shape gets its covers of every size up to the budget, each scored by the volume
/// it adds outside the whole body, not outside its own shape (a flange's sphere that bulges into
/// the palm adds nothing a false collision comes from; scored on its own shape, the best cover of
/// a short flange cylinder was one sphere 1 cm wider than it), and the budget is shared among the
/// shapes by dynamic programming: least added volume plus a price per sphere of
/// `kVolumePerSphere` of the body's volume (a sphere that takes less than that off the excess is
/// not worth a kernel lane; with no price a two-shape shoulder took 12 spheres where 4 did
/// nearly as well). Shape frame, per shape.
std::vector<std::vector<LocalSphere>> coverMeshBody(const std::vector<BodyShape>& shapes,
                                                    const SphereFitSettings& settings) {
  const int budget = std::max<int>(settings.max_per_body, static_cast<int>(shapes.size()));
  const int each = budget - static_cast<int>(shapes.size()) + 1;
  std::vector<std::vector<std::vector<LocalSphere>>> covers;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const BodyShape& s : shapes) {
    covers.push_back(shapeCovers(s, settings, each));
    for (const std::vector<LocalSphere>& cover : covers.back()) {
      for (const LocalSphere& ls : cover) {
        const Eigen::Vector3d c = s.body_T_shape * ls.c;
        lo = lo.cwiseMin(Eigen::Vector3d(c.array() - ls.r));
        hi = hi.cwiseMax(Eigen::Vector3d(c.array() + ls.r));
      }
    }
  }
  OutsideBody outside(shapes, lo, hi);
  constexpr double kVolumePerSphere = 0.005;
  const double price = kVolumePerSphere * outside.bodyVolume();
  // best[k][n]: the cover of shape k with n spheres that adds least (-1: none of that size).
  std::vector<std::vector<int>> best(shapes.size(), std::vector<int>(each + 1, -1));
  std::vector<std::vector<double>> added(shapes.size(), std::vector<double>(each + 1, 0));
  for (size_t k = 0; k < shapes.size(); ++k) {
    for (size_t c = 0; c < covers[k].size(); ++c) {
      const std::vector<LocalSphere>& cover = covers[k][c];
      const int n = static_cast<int>(cover.size());
      if (n < 1 || n > each) continue;
      std::vector<Eigen::Vector3d> centres;
      std::vector<double> radii;
      for (const LocalSphere& ls : cover) {
        centres.push_back(shapes[k].body_T_shape * ls.c);
        radii.push_back(ls.r);
      }
      const double v = outside.added(centres, radii);
      if (best[k][n] < 0 || v < added[k][n]) {
        best[k][n] = static_cast<int>(c);
        added[k][n] = v;
      }
    }
  }
  // total[k][u]: least added volume of shapes 0..k-1 with u spheres; choice[k][u]: shape k-1's n.
  constexpr double kNone = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> total(shapes.size() + 1, std::vector<double>(budget + 1, kNone));
  std::vector<std::vector<int>> choice(shapes.size() + 1, std::vector<int>(budget + 1, 0));
  total[0][0] = 0;
  for (size_t k = 0; k < shapes.size(); ++k) {
    for (int u = 0; u <= budget; ++u) {
      if (total[k][u] == kNone) continue;
      for (int n = 1; n <= each && u + n <= budget; ++n) {
        if (best[k][n] < 0) continue;
        const double t = total[k][u] + added[k][n] + price * n;
        if (t < total[k + 1][u + n]) {
          total[k + 1][u + n] = t;
          choice[k + 1][u + n] = n;
        }
      }
    }
  }
  int used = -1;
  for (int u = 0; u <= budget; ++u) {
    if (total[shapes.size()][u] < kNone &&
        (used < 0 || total[shapes.size()][u] < total[shapes.size()][used]))
      used = u;
  }
  if (used < 0) throw Error("sphere fit: no cover of a mesh body fits its budget");
  std::vector<std::vector<LocalSphere>> out(shapes.size());
  for (size_t k = shapes.size(); k > 0; --k) {
    const int n = choice[k][used];
    out[k - 1] = covers[k - 1][static_cast<size_t>(best[k - 1][n])];
    used -= n;
  }
  return out;
}

/// Spheres for a body of primitive shapes, covered analytically: the budget is shared by each
/// shape's natural count (at least one sphere per shape). Shape frame, per shape.
std::vector<std::vector<LocalSphere>> coverPrimitiveBody(const std::vector<BodyShape>& shapes,
                                                         const SphereFitSettings& settings) {
  int natural_total = 0;
  for (const BodyShape& s : shapes) natural_total += naturalCount(s, settings);
  std::vector<std::vector<LocalSphere>> local(shapes.size());
  for (size_t i = 0; i < shapes.size(); ++i) {
    const BodyShape& s = shapes[i];
    const int natural = naturalCount(s, settings);
    const int count = natural_total <= settings.max_per_body
                          ? natural
                          : std::max(1, natural * settings.max_per_body / natural_total);
    if (const auto* c = std::get_if<Cylinder>(&s.shape)) {
      coverCylinder(c->radius_m, c->length_m, count, local[i]);
    } else if (const auto* c = std::get_if<Capsule>(&s.shape)) {
      coverCapsule(*c, std::max(1, count - 2), local[i]);
    } else if (const auto* c = std::get_if<Sphere>(&s.shape)) {
      local[i].push_back({Eigen::Vector3d::Zero(), c->radius_m});
    } else if (const auto* b = std::get_if<Box>(&s.shape)) {
      coverBox(b->size_m, count, local[i]);
    }
  }
  return local;
}

}  // namespace

nlohmann::json SphereFitSettings::toJson() const {
  return {{"max_per_body", max_per_body},
          {"radial_excess", radial_excess},
          {"mesh_sample_spacing_m", mesh_sample_spacing_m}};
}

nlohmann::json SphereFitReport::toJson() const {
  nlohmann::json bodies_json = nlohmann::json::array();
  for (const BodySphereFit& b : bodies) {
    bodies_json.push_back({{"body", b.name},
                           {"spheres", b.spheres},
                           {"shapes", b.shapes},
                           {"covering_error_m", b.covering_error_m},
                           {"covering_tolerance_m", b.covering_tolerance_m},
                           {"excess_volume", b.excess_volume},
                           {"max_radius_m", b.max_radius_m}});
  }
  return {{"settings", settings.toJson()}, {"bodies", bodies_json}};
}

std::vector<Eigen::Vector3d> sampleBodySurface(const RobotModel& robot, int body,
                                               int samples_per_body, uint64_t seed) {
  const std::vector<BodyShape> shapes = bodyShapes(robot, body);
  std::vector<Eigen::Vector3d> out;
  if (shapes.empty()) return out;
  std::vector<double> cum;
  double total = 0;
  for (const BodyShape& s : shapes) cum.push_back(total += shapeArea(s));
  Rng rng(deriveSeed(seed, {static_cast<uint64_t>(body)}));
  for (int i = 0; i < samples_per_body; ++i) {
    const size_t k = static_cast<size_t>(
        std::lower_bound(cum.begin(), cum.end(), uniform01(rng) * total) - cum.begin());
    out.push_back(samplePoint(shapes[std::min(k, shapes.size() - 1)], rng));
  }
  return out;
}

SphereFitReport fitSphereModel(const RobotModel& robot, const SphereFitSettings& settings) {
  if (settings.max_per_body < 1)
    throw Error("sphere fit: max_per_body must be >= 1, got " +
                std::to_string(settings.max_per_body));
  if (!(settings.radial_excess > 0))
    throw Error("sphere fit: radial_excess must be > 0, got " +
                std::to_string(settings.radial_excess));
  if (!(settings.mesh_sample_spacing_m > 0)) {
    throw Error("sphere fit: mesh_sample_spacing_m must be > 0, got " +
                std::to_string(settings.mesh_sample_spacing_m));
  }
  SphereFitReport report;
  report.settings = settings;
  for (int body : robot.bodies()) {
    const std::vector<BodyShape> shapes = bodyShapes(robot, body);
    if (shapes.empty()) continue;
    const bool has_mesh = std::any_of(shapes.begin(), shapes.end(), [](const BodyShape& s) {
      return std::holds_alternative<Mesh>(s.shape);
    });
    const std::vector<std::vector<LocalSphere>> local =
        has_mesh ? coverMeshBody(shapes, settings) : coverPrimitiveBody(shapes, settings);
    for (size_t i = 0; i < shapes.size(); ++i) {
      for (const LocalSphere& ls : local[i])
        report.spheres.push_back({body, shapes[i].body_T_shape * ls.c, ls.r});
    }
    const BodySphereFit fit = measureBody(robot, body, shapes, report.spheres, 20000, 7);
    report.bodies.push_back(fit);
  }
  return report;
}

std::vector<BodySphereFit> measureSphereFit(const RobotModel& robot,
                                            const std::vector<CollisionSphere>& spheres,
                                            int samples_per_body, uint64_t seed) {
  std::vector<BodySphereFit> out;
  for (int body : robot.bodies()) {
    const std::vector<BodyShape> shapes = bodyShapes(robot, body);
    if (!shapes.empty())
      out.push_back(measureBody(robot, body, shapes, spheres, samples_per_body, seed));
  }
  return out;
}

namespace {

/// Bumped whenever the fit changes, so cached fits of older builds are not reused.
constexpr int kSphereFitVersion = 5;

/// Everything a default fit depends on: the URDF, every collision shape as loaded (convex
/// pieces included) and the fit settings.
std::string fitKey(const RobotModel& robot, const SphereFitSettings& settings) {
  std::string bytes = "spheres|v" + std::to_string(kSphereFitVersion) + "|" +
                      settings.toJson().dump() + "|" + robot.urdfText();
  auto add = [&](const double* p, size_t n) {
    bytes.append(reinterpret_cast<const char*>(p), n * sizeof(double));
  };
  for (const Link& link : robot.links()) {
    bytes += "|" + link.name + "|" + std::to_string(link.body);
    for (const PlacedShape& s : link.collision) {
      bytes += shapeKind(s.shape);
      add(s.parent_T_shape.matrix().data(), 16);
      std::visit(
          [&](const auto& shape) {
            using T = std::decay_t<decltype(shape)>;
            if constexpr (std::is_same_v<T, Mesh>) {
              for (const Eigen::Vector3d& v : shape.mesh->vertices) add(v.data(), 3);
            } else if constexpr (std::is_same_v<T, Box>) {
              add(shape.size_m.data(), 3);
            } else if constexpr (std::is_same_v<T, Sphere>) {
              add(&shape.radius_m, 1);
            } else {
              add(&shape.radius_m, 1);
              add(&shape.length_m, 1);
            }
          },
          s.shape);
    }
  }
  return hashDigits(contentHash(bytes));
}

std::optional<std::vector<CollisionSphere>> cachedFit(const RobotModel& robot,
                                                      const std::filesystem::path& file) {
  const nlohmann::json j = nlohmann::json::parse(readCacheFile(file), nullptr, false);
  if (!j.is_object() || !j.contains("spheres") || !j["spheres"].is_array()) return std::nullopt;
  std::vector<CollisionSphere> out;
  for (const nlohmann::json& s : j["spheres"]) {
    if (!s.is_array() || s.size() != 5 || !s[0].is_string()) return std::nullopt;
    const int body = robot.findLink(s[0].get<std::string>());
    if (body < 0 || robot.links()[static_cast<size_t>(body)].body != body) return std::nullopt;
    out.push_back({body,
                   Eigen::Vector3d(s[1].get<double>(), s[2].get<double>(), s[3].get<double>()),
                   s[4].get<double>()});
  }
  if (out.empty()) return std::nullopt;
  return out;
}

}  // namespace

std::vector<CollisionSphere> robotSpheres(const RobotModel& robot) {
  if (!robot.collisionSpheres().empty()) return robot.collisionSpheres();
  const SphereFitSettings settings;
  const std::filesystem::path folder = cacheFolder("spheres");
  const std::filesystem::path file =
      folder.empty() ? std::filesystem::path() : folder / (fitKey(robot, settings) + ".json");
  if (!file.empty() && std::filesystem::is_regular_file(file)) {
    if (std::optional<std::vector<CollisionSphere>> cached = cachedFit(robot, file)) return *cached;
    spdlog::warn("{}: sphere model cache {} is unreadable; fitting again", robot.source(),
                 file.string());
  }
  spdlog::info(
      "{}: no collision_spheres in the robot config; fitting them once (cached in {}; fmp robot "
      "spheres --write stores them in the config)",
      robot.source(), file.empty() ? std::string("no cache folder") : folder.string());
  std::vector<CollisionSphere> spheres = fitSphereModel(robot, settings).spheres;
  if (!file.empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const CollisionSphere& s : spheres) {
      list.push_back({robot.links()[static_cast<size_t>(s.body)].name, s.center_body.x(),
                      s.center_body.y(), s.center_body.z(), s.radius_m});
    }
    writeCacheFile(file, nlohmann::json{{"robot", robot.name()}, {"spheres", list}}.dump() + "\n");
  }
  return spheres;
}

}  // namespace fmp
