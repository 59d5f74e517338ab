// SphereChecker: SoA float kernel over blocks of configurations (FK, spheres, obstacles, self
// pairs) and double distances.
#include "fmp/core/sphere_checker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/sphere_model.h"

// The kernel is built three times (AVX-512, AVX2, baseline) and picked when the program starts.
// No clone may fuse multiply-adds (the TU is compiled with -ffp-contract=off), so every clone and
// the one-lane path round identically.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__)
#define FMP_KERNEL_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define FMP_KERNEL_CLONES
#endif
#define FMP_INLINE inline __attribute__((always_inline))

namespace fmp {

const char* checkerKindName(CheckerKind kind) {
  return kind == CheckerKind::Bullet ? "bullet" : "spheres";
}

CheckerKind parseCheckerKind(const std::string& name, const std::string& what) {
  if (name == "bullet") return CheckerKind::Bullet;
  if (name == "spheres") return CheckerKind::Spheres;
  throw Error(what + ": unknown checker '" + name + "' (choose bullet or spheres)");
}

int segmentSteps(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double resolution_rad) {
  return std::max(1, static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / resolution_rad)));
}

Eigen::VectorXd segmentPoint(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int i, int n) {
  return i == n ? b : Eigen::VectorXd(a + (b - a) * (static_cast<double>(i) / n));
}

std::vector<int> coarseToFineOrder(int n) {
  std::vector<int> order;
  order.reserve(static_cast<size_t>(std::max(n, 1)));
  order.push_back(n);
  int top = 1;
  while (top * 2 < n) top *= 2;
  for (int stride = top; stride >= 1; stride >>= 1) {
    for (int i = stride; i < n; i += 2 * stride) order.push_back(i);
  }
  return order;
}

namespace {

constexpr int kW = SphereChecker::kLanes;
enum ObstacleType : int { kBox = 0, kCylinder = 1, kSphere = 2, kCapsule = 3, kMesh = 4 };

// ---- exact triangle geometry (double) ----

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Triangles of one mesh obstacle in the base frame under an AABB tree (leaves of <= 4).
struct MeshTree {
  struct Node {
    Eigen::Vector3d lo, hi;
    int left{-1}, right{-1};  ///< children, or -1 for a leaf
    int first{0}, count{0};   ///< leaf triangles in `order`
  };
  std::vector<std::array<Eigen::Vector3d, 3>> tris;
  std::vector<int> order;
  std::vector<Node> nodes;

  static double boxDistance2(const Node& n, const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = (n.lo - p).cwiseMax(p - n.hi).cwiseMax(Eigen::Vector3d::Zero());
    return d.squaredNorm();
  }

  int build(int first, int count) {
    Node node;
    node.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    node.hi = -node.lo;
    for (int i = first; i < first + count; ++i) {
      for (const Eigen::Vector3d& v : tris[static_cast<size_t>(order[static_cast<size_t>(i)])]) {
        node.lo = node.lo.cwiseMin(v);
        node.hi = node.hi.cwiseMax(v);
      }
    }
    const int index = static_cast<int>(nodes.size());
    nodes.push_back(node);
    if (count <= 4) {
      nodes[static_cast<size_t>(index)].first = first;
      nodes[static_cast<size_t>(index)].count = count;
      return index;
    }
    int axis;
    (node.hi - node.lo).maxCoeff(&axis);
    auto centre = [&](int t) {
      const auto& tr = tris[static_cast<size_t>(t)];
      return tr[0][axis] + tr[1][axis] + tr[2][axis];
    };
    const int mid = first + count / 2;
    std::nth_element(
        order.begin() + first, order.begin() + mid, order.begin() + first + count,
        [&](int x, int y) { return centre(x) < centre(y) || (centre(x) == centre(y) && x < y); });
    const int left = build(first, mid - first);
    const int right = build(mid, first + count - mid);
    nodes[static_cast<size_t>(index)].left = left;
    nodes[static_cast<size_t>(index)].right = right;
    return index;
  }

  /// True when a triangle comes closer than `radius` to p.
  bool within(const Eigen::Vector3d& p, double radius) const {
    const double r2 = radius * radius;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes[static_cast<size_t>(stack[--top])];
      if (boxDistance2(n, p) >= r2) continue;
      if (n.left < 0) {
        for (int i = n.first; i < n.first + n.count; ++i) {
          const auto& t = tris[static_cast<size_t>(order[static_cast<size_t>(i)])];
          if ((closestOnTriangle(p, t[0], t[1], t[2]) - p).squaredNorm() < r2) return true;
        }
      } else if (top < 62) {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
    return false;
  }

  /// Nearest surface point to p if closer than `limit` (returns false otherwise).
  bool nearest(const Eigen::Vector3d& p, double limit, Eigen::Vector3d& closest) const {
    double best2 = limit * limit;
    bool found = false;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes[static_cast<size_t>(stack[--top])];
      if (boxDistance2(n, p) >= best2) continue;
      if (n.left < 0) {
        for (int i = n.first; i < n.first + n.count; ++i) {
          const auto& t = tris[static_cast<size_t>(order[static_cast<size_t>(i)])];
          const Eigen::Vector3d c = closestOnTriangle(p, t[0], t[1], t[2]);
          const double d2 = (c - p).squaredNorm();
          if (d2 < best2) {
            best2 = d2;
            closest = c;
            found = true;
          }
        }
      } else if (top < 62) {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
    return found;
  }
};

/// One obstacle as the kernels see it.
struct ObstacleData {
  int type{kBox};
  int source{-1};  ///< index in the scene's obstacle list
  // float kernel: local = rt (p - t)
  float rt[9]{};
  float t[3]{};
  float h[3]{};  ///< box half extents | cylinder, capsule: radius, half length | sphere: radius
  // double distances
  Eigen::Isometry3d shape_T_base{Eigen::Isometry3d::Identity()};
  Eigen::Vector3d hd{Eigen::Vector3d::Zero()};
  std::shared_ptr<const MeshTree> mesh;
};

/// Signed distance from p (base frame) to the obstacle, with the closest surface point (base
/// frame) and the unit gradient (pointing away from the obstacle).
double obstacleSdf(const ObstacleData& o, const Eigen::Vector3d& p_base,
                   Eigen::Vector3d& closest_base, Eigen::Vector3d& normal_base) {
  if (o.type == kMesh) {
    Eigen::Vector3d c;
    if (!o.mesh->nearest(p_base, std::numeric_limits<double>::infinity(), c))
      c = p_base + Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d d = p_base - c;
    const double n = d.norm();
    closest_base = c;
    normal_base = n > 1e-12 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitZ();
    return n;
  }
  const Eigen::Isometry3d base_T_shape = o.shape_T_base.inverse();
  const Eigen::Vector3d p = o.shape_T_base * p_base;
  Eigen::Vector3d c, n;
  double dist;
  if (o.type == kBox) {
    const Eigen::Vector3d q = p.cwiseAbs() - o.hd;
    if (q.maxCoeff() > 0) {
      c = p.cwiseMax(-o.hd).cwiseMin(o.hd);
      const Eigen::Vector3d d = p - c;
      dist = d.norm();
      n = d / dist;
    } else {
      int k;
      dist = q.maxCoeff(&k);
      n = Eigen::Vector3d::Zero();
      n[k] = p[k] >= 0 ? 1.0 : -1.0;
      c = p;
      c[k] = n[k] * o.hd[k];
    }
  } else if (o.type == kCylinder) {
    const double rho = p.head<2>().norm();
    const Eigen::Vector2d u =
        rho > 1e-12 ? Eigen::Vector2d(p.head<2>() / rho) : Eigen::Vector2d(1, 0);
    const double dr = rho - o.hd[0], dz = std::abs(p.z()) - o.hd[1];
    if (dr > 0 || dz > 0) {
      c << std::min(rho, o.hd[0]) * u, std::clamp(p.z(), -o.hd[1], o.hd[1]);
      const Eigen::Vector3d d = p - c;
      dist = d.norm();
      n = d / dist;
    } else if (dr > dz) {
      dist = dr;
      n << u, 0;
      c << o.hd[0] * u, p.z();
    } else {
      dist = dz;
      n << 0, 0, p.z() >= 0 ? 1.0 : -1.0;
      c << p.x(), p.y(), n.z() * o.hd[1];
    }
  } else {
    const Eigen::Vector3d axis_point(
        0, 0, o.type == kCapsule ? std::clamp(p.z(), -o.hd[1], o.hd[1]) : 0.0);
    const Eigen::Vector3d d = p - axis_point;
    const double len = d.norm();
    n = len > 1e-12 ? Eigen::Vector3d(d / len) : Eigen::Vector3d::UnitZ();
    dist = len - o.hd[0];
    c = axis_point + n * o.hd[0];
  }
  closest_base = base_T_shape * c;
  normal_base = base_T_shape.linear() * n;
  return dist;
}

/// The signed distance of obstacleSdf alone (no closest point, no normal): what the sphere loops
/// compare; the winner's witness comes from obstacleSdf. Not for meshes.
double obstacleDistance(const ObstacleData& o, const Eigen::Vector3d& p_base) {
  const Eigen::Vector3d p = o.shape_T_base * p_base;
  if (o.type == kBox) {
    const Eigen::Vector3d q = p.cwiseAbs() - o.hd;
    const double m = q.maxCoeff();
    return m > 0 ? q.cwiseMax(0.0).norm() : m;
  }
  if (o.type == kCylinder) {
    const double dr = p.head<2>().norm() - o.hd[0], dz = std::abs(p.z()) - o.hd[1];
    if (dr > 0 || dz > 0) return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
    return std::max(dr, dz);
  }
  const double z = o.type == kCapsule ? std::clamp(p.z(), -o.hd[1], o.hd[1]) : 0.0;
  return (p - Eigen::Vector3d(0, 0, z)).norm() - o.hd[0];
}

// ---- the float kernel ----

/// One body's forward-kinematics step: pose = parent pose · parent_T_joint · motion(value).
struct BodyStep {
  int link{-1};
  int parent{-1};     ///< index in Model::steps, -1 for the root body
  float fixed[12]{};  ///< parent_T_joint (root: base_T_root): rotation row-major, then translation
  float axis[3]{0, 0, 1};
  int motion{0};   ///< 0 none, 1 revolute about z, 2 revolute about any axis, 3 prismatic
  int column{-1};  ///< q column that drives it, -1 for a constant value
  float scale{1}, offset{0};  ///< value = scale · q[column] + offset
  int sphere_begin{0}, sphere_end{0};
  int group_begin{0}, group_end{0};  ///< sphere groups (the middle level of the hierarchy)
  float bound_c[3]{};                ///< bounding sphere of the body's spheres, body frame
  float bound_r{0};
};

/// Up to kGroupSize consecutive spheres of one body under their own bounding sphere.
struct SphereGroup {
  int sphere_begin{0}, sphere_end{0};
  float bound_c[3]{};  ///< body frame
  float bound_r{0};
};
constexpr int kGroupSize = 4;

struct SelfPair {
  int a, b;  ///< indices in Model::steps, a < b
};

}  // namespace

/// Immutable robot data shared by clones.
struct SphereChecker::Model {
  const RobotModel* robot{nullptr};
  std::vector<CollisionSphere> spheres;  ///< grouped by body, in `steps` order
  std::vector<float> sphere_c;           ///< 3 per sphere, body frame
  std::vector<float> sphere_r;           ///< padded radius
  std::vector<BodyStep> steps;           ///< bodies, parents first
  std::vector<SphereGroup> groups;       ///< by body, in step order
  std::vector<int> body_step;            ///< link index -> step index (-1 when not a body)
  std::vector<SelfPair> self_pairs;
  /// Bodies with collision geometry but no spheres (link indices), and their enabled pairs with
  /// every other body with geometry: `focusAt` names them always.
  std::vector<int> bare_bodies;
  std::vector<std::pair<int, int>> bare_self_pairs;
  double reach_m{0};  ///< every sphere stays within this of the root origin
  Eigen::Vector3d reach_centre{Eigen::Vector3d::Zero()};
};

namespace {

struct Scratch {
  std::vector<float> pose;           ///< steps x 12 x lanes
  std::vector<float> centres;        ///< spheres x 3 x lanes
  std::vector<float> bounds;         ///< steps x 3 x lanes
  std::vector<float> group_centres;  ///< groups x 3 x lanes
  std::vector<float> q;              ///< dof x lanes
};

/// sin and cos of a float angle (|x| < 1e5): Cody–Waite reduction to [−π/4, π/4], then Cephes'
/// minimax polynomials (absolute error ~1e-7, far inside the radius pad).
FMP_INLINE void sinCos(float x, float& s, float& c) {
  const float k = (x * 0.636619772f + 12582912.0f) - 12582912.0f;
  const float r =
      ((x - k * 1.5703125f) - k * 4.837512969970703125e-4f) - k * 7.54978995489188216e-8f;
  const float r2 = r * r;
  const float sr =
      r + r * r2 * (-1.6666654611e-1f + r2 * (8.3321608736e-3f + r2 * -1.9515295891e-4f));
  const float cr =
      1.0f - 0.5f * r2 +
      r2 * r2 *
          (4.166664568298827e-2f + r2 * (-1.388731625493765e-3f + r2 * 2.443315711809948e-5f));
  const int quadrant = static_cast<int>(k);
  const bool swap = (quadrant & 1) != 0;
  const float sign_s = (quadrant & 2) != 0 ? -1.0f : 1.0f;
  const float sign_c = ((quadrant + 1) & 2) != 0 ? -1.0f : 1.0f;
  s = sign_s * (swap ? cr : sr);
  c = sign_c * (swap ? sr : cr);
}

template <int L>
FMP_INLINE void forwardKinematicsBlock(const SphereChecker::Model& m, Scratch& w) {
  float* pose = w.pose.data();
  const float* q = w.q.data();
  for (size_t si = 0; si < m.steps.size(); ++si) {
    const BodyStep& st = m.steps[si];
    float* __restrict out = pose + si * 12 * L;
    if (st.parent < 0) {
      for (int k = 0; k < 12; ++k) {
        for (int l = 0; l < L; ++l) out[k * L + l] = st.fixed[k];
      }
    } else {
      const float* __restrict p = pose + static_cast<size_t>(st.parent) * 12 * L;
      const float f[12] = {st.fixed[0], st.fixed[1], st.fixed[2],  st.fixed[3],
                           st.fixed[4], st.fixed[5], st.fixed[6],  st.fixed[7],
                           st.fixed[8], st.fixed[9], st.fixed[10], st.fixed[11]};
      // out = parent · fixed
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          for (int l = 0; l < L; ++l) {
            out[(3 * r + c) * L + l] = p[(3 * r + 0) * L + l] * f[0 + c] +
                                       p[(3 * r + 1) * L + l] * f[3 + c] +
                                       p[(3 * r + 2) * L + l] * f[6 + c];
          }
        }
        for (int l = 0; l < L; ++l) {
          out[(9 + r) * L + l] = p[(3 * r + 0) * L + l] * f[9] + p[(3 * r + 1) * L + l] * f[10] +
                                 p[(3 * r + 2) * L + l] * f[11] + p[(9 + r) * L + l];
        }
      }
    }
    if (st.motion == 0) continue;
    alignas(64) float value[L];
    for (int l = 0; l < L; ++l)
      value[l] = st.column >= 0 ? st.scale * q[st.column * L + l] + st.offset : st.offset;
    if (st.motion == 3) {
      for (int r = 0; r < 3; ++r) {
        for (int l = 0; l < L; ++l) {
          out[(9 + r) * L + l] = out[(9 + r) * L + l] + (out[(3 * r) * L + l] * st.axis[0] +
                                                         out[(3 * r + 1) * L + l] * st.axis[1] +
                                                         out[(3 * r + 2) * L + l] * st.axis[2]) *
                                                            value[l];
        }
      }
      continue;
    }
    alignas(64) float s[L], c[L];
    for (int l = 0; l < L; ++l) sinCos(value[l], s[l], c[l]);
    if (st.motion == 1) {
      // R · Rz: column 0 ← c·col0 + s·col1, column 1 ← c·col1 − s·col0.
      for (int r = 0; r < 3; ++r) {
        for (int l = 0; l < L; ++l) {
          const float a0 = out[(3 * r) * L + l], a1 = out[(3 * r + 1) * L + l];
          out[(3 * r) * L + l] = c[l] * a0 + s[l] * a1;
          out[(3 * r + 1) * L + l] = c[l] * a1 - s[l] * a0;
        }
      }
    } else {
      const float kx = st.axis[0], ky = st.axis[1], kz = st.axis[2];
      for (int l = 0; l < L; ++l) {
        const float cc = c[l], ss = s[l], t = 1.0f - cc;
        const float m00 = cc + t * kx * kx, m01 = t * kx * ky - ss * kz,
                    m02 = t * kx * kz + ss * ky;
        const float m10 = t * kx * ky + ss * kz, m11 = cc + t * ky * ky,
                    m12 = t * ky * kz - ss * kx;
        const float m20 = t * kx * kz - ss * ky, m21 = t * ky * kz + ss * kx,
                    m22 = cc + t * kz * kz;
        for (int r = 0; r < 3; ++r) {
          const float a0 = out[(3 * r) * L + l], a1 = out[(3 * r + 1) * L + l],
                      a2 = out[(3 * r + 2) * L + l];
          out[(3 * r) * L + l] = a0 * m00 + a1 * m10 + a2 * m20;
          out[(3 * r + 1) * L + l] = a0 * m01 + a1 * m11 + a2 * m21;
          out[(3 * r + 2) * L + l] = a0 * m02 + a1 * m12 + a2 * m22;
        }
      }
    }
  }
}

/// World positions of a body's spheres and of its bounding sphere.
template <int L>
FMP_INLINE void placeBody(const SphereChecker::Model& m, Scratch& w, size_t si) {
  const BodyStep& st = m.steps[si];
  const float* __restrict p = w.pose.data() + si * 12 * L;
  auto place = [&](const float* local, float* __restrict out) {
    for (int r = 0; r < 3; ++r) {
      for (int l = 0; l < L; ++l) {
        out[r * L + l] = p[(3 * r) * L + l] * local[0] + p[(3 * r + 1) * L + l] * local[1] +
                         p[(3 * r + 2) * L + l] * local[2] + p[(9 + r) * L + l];
      }
    }
  };
  place(st.bound_c, w.bounds.data() + si * 3 * L);
  for (int g = st.group_begin; g < st.group_end; ++g) {
    place(m.groups[static_cast<size_t>(g)].bound_c,
          w.group_centres.data() + static_cast<size_t>(g) * 3 * L);
  }
  for (int s = st.sphere_begin; s < st.sphere_end; ++s) {
    place(m.sphere_c.data() + 3 * s, w.centres.data() + static_cast<size_t>(s) * 3 * L);
  }
}

/// hit[l] |= (sphere at centre c, radius r, touches obstacle o) for lanes with live[l]. The
/// obstacle's numbers are copied to locals and the arrays are restrict-qualified so the lane
/// loops vectorise.
template <int L>
FMP_INLINE void obstacleHit(const ObstacleData& o, const float* __restrict c, float r,
                            const int32_t* __restrict live, int32_t* __restrict hit) {
  const float* __restrict x = c;
  const float* __restrict y = c + L;
  const float* __restrict z = c + 2 * L;
  if (o.type == kMesh) {
    for (int l = 0; l < L; ++l) {
      if (live[l] && !hit[l] &&
          o.mesh->within(Eigen::Vector3d(x[l], y[l], z[l]), static_cast<double>(r)))
        hit[l] = 1;
    }
    return;
  }
  const float r0 = o.rt[0], r1 = o.rt[1], r2 = o.rt[2], r3 = o.rt[3], r4 = o.rt[4], r5 = o.rt[5],
              r6 = o.rt[6], r7 = o.rt[7], r8 = o.rt[8];
  const float t0 = o.t[0], t1 = o.t[1], t2 = o.t[2];
  const float h0 = o.h[0], h1 = o.h[1], h2 = o.h[2];
  alignas(64) float px[L], py[L], pz[L];
  for (int l = 0; l < L; ++l) {
    const float dx = x[l] - t0, dy = y[l] - t1, dz = z[l] - t2;
    px[l] = r0 * dx + r1 * dy + r2 * dz;
    py[l] = r3 * dx + r4 * dy + r5 * dz;
    pz[l] = r6 * dx + r7 * dy + r8 * dz;
  }
  switch (o.type) {
    case kBox: {
      const float rr = r * r;
      for (int l = 0; l < L; ++l) {
        const float ox = std::max(std::abs(px[l]) - h0, 0.0f),
                    oy = std::max(std::abs(py[l]) - h1, 0.0f),
                    oz = std::max(std::abs(pz[l]) - h2, 0.0f);
        const float d2 = ox * ox + oy * oy + oz * oz;
        hit[l] |= live[l] & (d2 < rr ? 1 : 0);
      }
      break;
    }
    case kCylinder: {
      const float rr = r * r;
      for (int l = 0; l < L; ++l) {
        const float dr = std::max(std::sqrt(px[l] * px[l] + py[l] * py[l]) - h0, 0.0f);
        const float dh = std::max(std::abs(pz[l]) - h1, 0.0f);
        const float d2 = dr * dr + dh * dh;
        hit[l] |= live[l] & (d2 < rr ? 1 : 0);
      }
      break;
    }
    default: {  // sphere (h1 = 0) and capsule
      const float rs = r + h0, rr = rs * rs;
      for (int l = 0; l < L; ++l) {
        const float zc = std::min(std::max(pz[l], -h1), h1);
        const float ez = pz[l] - zc;
        const float d2 = px[l] * px[l] + py[l] * py[l] + ez * ez;
        hit[l] |= live[l] & (d2 < rr ? 1 : 0);
      }
      break;
    }
  }
}

template <int L>
FMP_INLINE bool anyLane(const int32_t* v) {
  if constexpr (L % 2 == 0) {
    // Whole words at a time: the flags are 0/1, so any set bit is a set lane.
    uint64_t words[L / 2];
    std::memcpy(words, v, sizeof(words));
    uint64_t a = 0;
    for (int i = 0; i < L / 2; ++i) a |= words[i];
    return a != 0;
  } else {
    int32_t a = 0;
    for (int l = 0; l < L; ++l) a |= v[l];
    return a != 0;
  }
}

/// Flags lanes in collision. `done[l]` lanes are skipped (already flagged, or padding); with
/// `any` the kernel returns at the first flagged lane.
template <int L>
FMP_INLINE void kernel(const SphereChecker::Model& m, const std::vector<ObstacleData>& obstacles,
                       Scratch& w, float clearance, bool scene, bool self, bool any, int32_t* flag,
                       const int32_t* padding) {
  forwardKinematicsBlock<L>(m, w);
  alignas(64) int32_t live[L], near[L], group_near[L];
  for (int l = 0; l < L; ++l) {
    flag[l] = 0;
  }
  auto refreshLive = [&] {
    int32_t a = 0;
    for (int l = 0; l < L; ++l) {
      live[l] = (flag[l] | padding[l]) ? 0 : 1;
      a |= live[l];
    }
    return a != 0;
  };
  if (!refreshLive()) return;
  for (size_t si = 0; si < m.steps.size(); ++si) {
    const BodyStep& st = m.steps[si];
    if (st.sphere_begin == st.sphere_end) continue;
    placeBody<L>(m, w, si);
    if (!scene) continue;
    const float* bc = w.bounds.data() + si * 3 * L;
    for (const ObstacleData& o : obstacles) {
      for (int l = 0; l < L; ++l) near[l] = 0;
      obstacleHit<L>(o, bc, st.bound_r + clearance, live, near);
      if (!anyLane<L>(near)) continue;
      const bool one_group = st.group_end - st.group_begin == 1;
      for (int g = st.group_begin; g < st.group_end; ++g) {
        const SphereGroup& group = m.groups[static_cast<size_t>(g)];
        const int32_t* lanes = near;
        if (!one_group) {
          for (int l = 0; l < L; ++l) group_near[l] = 0;
          obstacleHit<L>(o, w.group_centres.data() + static_cast<size_t>(g) * 3 * L,
                         group.bound_r + clearance, near, group_near);
          if (!anyLane<L>(group_near)) continue;
          lanes = group_near;
        }
        for (int s = group.sphere_begin; s < group.sphere_end; ++s) {
          obstacleHit<L>(o, w.centres.data() + static_cast<size_t>(s) * 3 * L,
                         m.sphere_r[static_cast<size_t>(s)] + clearance, lanes, flag);
        }
      }
      if (anyLane<L>(flag)) {
        if (any || !refreshLive()) return;
      }
    }
  }
  if (!self) return;
  for (const SelfPair& pair : m.self_pairs) {
    const BodyStep& a = m.steps[static_cast<size_t>(pair.a)];
    const BodyStep& b = m.steps[static_cast<size_t>(pair.b)];
    const float* ca = w.bounds.data() + static_cast<size_t>(pair.a) * 3 * L;
    const float* cb = w.bounds.data() + static_cast<size_t>(pair.b) * 3 * L;
    const float rb = a.bound_r + b.bound_r;
    for (int l = 0; l < L; ++l) {
      const float dx = ca[l] - cb[l], dy = ca[L + l] - cb[L + l],
                  dz = ca[2 * L + l] - cb[2 * L + l];
      near[l] = live[l] & (dx * dx + dy * dy + dz * dz < rb * rb ? 1 : 0);
    }
    if (!anyLane<L>(near)) continue;
    // Group pairs next (the middle level): only spheres of groups whose bounds meet are paired.
    const bool one_group = a.group_end - a.group_begin == 1 && b.group_end - b.group_begin == 1;
    for (int ga = a.group_begin; ga < a.group_end; ++ga) {
      const SphereGroup& group_a = m.groups[static_cast<size_t>(ga)];
      const float* gca = w.group_centres.data() + static_cast<size_t>(ga) * 3 * L;
      for (int gb = b.group_begin; gb < b.group_end; ++gb) {
        const SphereGroup& group_b = m.groups[static_cast<size_t>(gb)];
        const int32_t* lanes = near;
        if (!one_group) {
          const float* gcb = w.group_centres.data() + static_cast<size_t>(gb) * 3 * L;
          const float rg = group_a.bound_r + group_b.bound_r;
          for (int l = 0; l < L; ++l) {
            const float dx = gca[l] - gcb[l], dy = gca[L + l] - gcb[L + l],
                        dz = gca[2 * L + l] - gcb[2 * L + l];
            group_near[l] = near[l] & (dx * dx + dy * dy + dz * dz < rg * rg ? 1 : 0);
          }
          if (!anyLane<L>(group_near)) continue;
          lanes = group_near;
        }
        for (int i = group_a.sphere_begin; i < group_a.sphere_end; ++i) {
          const float* si = w.centres.data() + static_cast<size_t>(i) * 3 * L;
          for (int j = group_b.sphere_begin; j < group_b.sphere_end; ++j) {
            const float* sj = w.centres.data() + static_cast<size_t>(j) * 3 * L;
            const float rs =
                m.sphere_r[static_cast<size_t>(i)] + m.sphere_r[static_cast<size_t>(j)];
            for (int l = 0; l < L; ++l) {
              const float dx = si[l] - sj[l], dy = si[L + l] - sj[L + l],
                          dz = si[2 * L + l] - sj[2 * L + l];
              flag[l] |= lanes[l] & (dx * dx + dy * dy + dz * dz < rs * rs ? 1 : 0);
            }
          }
        }
      }
    }
    if (anyLane<L>(flag)) {
      if (any || !refreshLive()) return;
    }
  }
}

FMP_KERNEL_CLONES void kernelBlock(const SphereChecker::Model& m,
                                   const std::vector<ObstacleData>& obstacles, Scratch& w,
                                   float clearance, bool scene, bool self, bool any, int32_t* flag,
                                   const int32_t* padding) {
  kernel<kW>(m, obstacles, w, clearance, scene, self, any, flag, padding);
}

void kernelSingle(const SphereChecker::Model& m, const std::vector<ObstacleData>& obstacles,
                  Scratch& w, float clearance, bool scene, bool self, bool any, int32_t* flag,
                  const int32_t* padding) {
  kernel<1>(m, obstacles, w, clearance, scene, self, any, flag, padding);
}

/// Columns 0.. of `block` (dof x kLanes) get the segment configurations order[start..], at most
/// kLanes of them, computed in place (motion checks are a hot loop); returns how many.
int fillSegmentBlock(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int n,
                     const std::vector<int>& order, size_t start, Eigen::MatrixXd& block) {
  const int count =
      static_cast<int>(std::min<size_t>(static_cast<size_t>(block.cols()), order.size() - start));
  for (int i = 0; i < count; ++i) {
    const int k = order[start + static_cast<size_t>(i)];
    if (k == n) {
      block.col(i) = b;
    } else {
      block.col(i) = a + (b - a) * (static_cast<double>(k) / n);
    }
  }
  return count;
}

void toFloat12(const Eigen::Isometry3d& t, float* out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[3 * r + c] = static_cast<float>(t.linear()(r, c));
    out[9 + r] = static_cast<float>(t.translation()[r]);
  }
}

std::shared_ptr<const SphereChecker::Model> buildModel(
    const RobotModel& robot, const std::vector<CollisionSphere>& spheres) {
  auto m = std::make_shared<SphereChecker::Model>();
  m->robot = &robot;
  KinematicsData kin(robot);
  forwardKinematicsUnchecked(robot, kin, robot.neutralConfiguration());
  const std::vector<Link>& links = robot.links();
  const std::vector<Joint>& joints = robot.joints();
  m->body_step.assign(links.size(), -1);
  for (int body : robot.bodies()) {
    BodyStep st;
    st.link = body;
    const Link& link = links[static_cast<size_t>(body)];
    if (link.parent_joint < 0) {
      toFloat12(kin.base_T_link[static_cast<size_t>(body)], st.fixed);  // base_T_root
    } else {
      const Joint& j = joints[static_cast<size_t>(link.parent_joint)];
      const int parent_body = links[static_cast<size_t>(j.parent_link)].body;
      st.parent = m->body_step[static_cast<size_t>(parent_body)];
      if (st.parent < 0)
        throw Error(robot.source() + ": body '" + link.name + "' comes before its parent");
      const Eigen::Isometry3d fixed = kin.base_T_link[static_cast<size_t>(parent_body)].inverse() *
                                      kin.base_T_link[static_cast<size_t>(j.parent_link)] *
                                      j.parent_T_joint;
      toFloat12(fixed, st.fixed);
      for (int k = 0; k < 3; ++k) st.axis[k] = static_cast<float>(j.axis[k]);
      if (j.type == JointType::Prismatic) {
        st.motion = 3;
      } else if (j.type == JointType::Revolute || j.type == JointType::Continuous) {
        st.motion = (j.axis - Eigen::Vector3d::UnitZ()).norm() < 1e-12 ? 1 : 2;
      }
      if (j.mimic_of >= 0) {
        const Joint& src = joints[static_cast<size_t>(j.mimic_of)];
        st.column = src.chain_index;
        st.scale = static_cast<float>(j.mimic_multiplier);
        st.offset = static_cast<float>(src.chain_index >= 0
                                           ? j.mimic_offset
                                           : j.mimic_multiplier * src.held_value + j.mimic_offset);
      } else {
        st.column = j.chain_index;
        st.offset = j.chain_index >= 0 ? 0.0f : static_cast<float>(j.held_value);
      }
    }
    m->body_step[static_cast<size_t>(body)] = static_cast<int>(m->steps.size());
    m->steps.push_back(st);
  }
  // Spheres grouped by body in step order; bounding spheres; reach.
  std::vector<double> chain_reach(m->steps.size(), 0.0);
  for (size_t si = 0; si < m->steps.size(); ++si) {
    BodyStep& st = m->steps[si];
    const Link& link = links[static_cast<size_t>(st.link)];
    double travel = 0;
    if (link.parent_joint >= 0) {
      const Joint& j = joints[static_cast<size_t>(link.parent_joint)];
      if (j.type == JointType::Prismatic) travel = std::max(std::abs(j.lower), std::abs(j.upper));
      if (!std::isfinite(travel)) travel = 1e3;
    }
    const Eigen::Vector3d offset(st.fixed[9], st.fixed[10], st.fixed[11]);
    chain_reach[si] =
        (st.parent >= 0 ? chain_reach[static_cast<size_t>(st.parent)] + offset.norm() : 0.0) +
        travel;
    st.sphere_begin = static_cast<int>(m->spheres.size());
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                    hi = -lo;
    for (const CollisionSphere& s : spheres) {
      if (s.body != st.link) continue;
      m->spheres.push_back(s);
      lo = lo.cwiseMin(s.center_body);
      hi = hi.cwiseMax(s.center_body);
    }
    st.sphere_end = static_cast<int>(m->spheres.size());
    if (st.sphere_end == st.sphere_begin) continue;
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    double radius = 0;
    for (int s = st.sphere_begin; s < st.sphere_end; ++s) {
      const CollisionSphere& sp = m->spheres[static_cast<size_t>(s)];
      radius = std::max(radius, (sp.center_body - centre).norm() + sp.radius_m);
      for (int k = 0; k < 3; ++k) m->sphere_c.push_back(static_cast<float>(sp.center_body[k]));
      m->sphere_r.push_back(static_cast<float>(sp.radius_m + SphereChecker::kFloatPad_m));
      m->reach_m = std::max(m->reach_m, chain_reach[si] + sp.center_body.norm() + sp.radius_m);
    }
    for (int k = 0; k < 3; ++k) st.bound_c[k] = static_cast<float>(centre[k]);
    // The bound is padded twice: its own float rounding, and it must contain the padded spheres.
    st.bound_r = static_cast<float>(radius + 2 * SphereChecker::kFloatPad_m);
    st.group_begin = static_cast<int>(m->groups.size());
    for (int g = st.sphere_begin; g < st.sphere_end; g += kGroupSize) {
      SphereGroup group;
      group.sphere_begin = g;
      group.sphere_end = std::min(g + kGroupSize, st.sphere_end);
      Eigen::Vector3d glo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                      ghi = -glo;
      for (int k = group.sphere_begin; k < group.sphere_end; ++k) {
        glo = glo.cwiseMin(m->spheres[static_cast<size_t>(k)].center_body);
        ghi = ghi.cwiseMax(m->spheres[static_cast<size_t>(k)].center_body);
      }
      const Eigen::Vector3d gc = 0.5 * (glo + ghi);
      double gr = 0;
      for (int k = group.sphere_begin; k < group.sphere_end; ++k) {
        const CollisionSphere& sp = m->spheres[static_cast<size_t>(k)];
        gr = std::max(gr, (sp.center_body - gc).norm() + sp.radius_m);
      }
      for (int k = 0; k < 3; ++k) group.bound_c[k] = static_cast<float>(gc[k]);
      group.bound_r = static_cast<float>(gr + 2 * SphereChecker::kFloatPad_m);
      m->groups.push_back(group);
    }
    st.group_end = static_cast<int>(m->groups.size());
  }
  for (const CollisionSphere& s : spheres) {
    if (s.body < 0 || static_cast<size_t>(s.body) >= links.size() ||
        m->body_step[static_cast<size_t>(s.body)] < 0) {
      throw Error(robot.source() + ": a sphere is attached to link index " +
                  std::to_string(s.body) + ", which is not a body");
    }
  }
  const float* root = m->steps.front().fixed;
  m->reach_centre = Eigen::Vector3d(root[9], root[10], root[11]);
  for (size_t a = 0; a < m->steps.size(); ++a) {
    for (size_t b = a + 1; b < m->steps.size(); ++b) {
      const BodyStep& sa = m->steps[a];
      const BodyStep& sb = m->steps[b];
      if (sa.sphere_begin == sa.sphere_end || sb.sphere_begin == sb.sphere_end) continue;
      if (robot.adjacent(sa.link, sb.link) || robot.collisionDisabled(sa.link, sb.link)) continue;
      m->self_pairs.push_back({static_cast<int>(a), static_cast<int>(b)});
    }
  }
  std::vector<char> has_geometry(links.size(), 0);
  for (const Link& link : links) {
    if (!link.collision.empty()) has_geometry[static_cast<size_t>(link.body)] = 1;
  }
  auto bare = [&](const BodyStep& st) {
    return has_geometry[static_cast<size_t>(st.link)] && st.sphere_begin == st.sphere_end;
  };
  for (size_t a = 0; a < m->steps.size(); ++a) {
    const BodyStep& sa = m->steps[a];
    if (bare(sa)) m->bare_bodies.push_back(sa.link);
    for (size_t b = a + 1; b < m->steps.size(); ++b) {
      const BodyStep& sb = m->steps[b];
      if (!(bare(sa) || bare(sb)) || !has_geometry[static_cast<size_t>(sa.link)] ||
          !has_geometry[static_cast<size_t>(sb.link)])
        continue;
      if (robot.adjacent(sa.link, sb.link) || robot.collisionDisabled(sa.link, sb.link)) continue;
      m->bare_self_pairs.emplace_back(sa.link, sb.link);
    }
  }
  return m;
}

ObstacleData makeObstacle(const Obstacle& ob, int index) {
  ObstacleData o;
  o.source = index;
  const std::string name = "obstacle '" + ob.name + "'";
  if (const auto* b = std::get_if<Box>(&ob.shape)) {
    if (!(b->size_m.minCoeff() > 0)) throw Error(name + ": box size must be > 0");
    o.type = kBox;
    o.hd = b->size_m / 2;
  } else if (const auto* c = std::get_if<Cylinder>(&ob.shape)) {
    if (!(c->radius_m > 0 && c->length_m > 0))
      throw Error(name + ": cylinder radius and length must be > 0");
    o.type = kCylinder;
    o.hd = Eigen::Vector3d(c->radius_m, c->length_m / 2, 0);
  } else if (const auto* s = std::get_if<Sphere>(&ob.shape)) {
    if (!(s->radius_m > 0)) throw Error(name + ": sphere radius must be > 0");
    o.type = kSphere;
    o.hd = Eigen::Vector3d(s->radius_m, 0, 0);
  } else if (const auto* cap = std::get_if<Capsule>(&ob.shape)) {
    if (!(cap->radius_m > 0 && cap->length_m >= 0))
      throw Error(name + ": capsule radius must be > 0 and length >= 0");
    o.type = kCapsule;
    o.hd = Eigen::Vector3d(cap->radius_m, cap->length_m / 2, 0);
  } else {
    const auto& mesh = std::get<Mesh>(ob.shape);
    if (!mesh.mesh || mesh.mesh->faces.empty()) throw Error(name + ": mesh is empty");
    auto tree = std::make_shared<MeshTree>();
    const auto& v = mesh.mesh->vertices;
    for (const Eigen::Vector3i& f : mesh.mesh->faces) {
      for (int k = 0; k < 3; ++k) {
        if (f[k] < 0 || static_cast<size_t>(f[k]) >= v.size()) {
          throw Error(name + ": mesh face index " + std::to_string(f[k]) + " out of range");
        }
      }
      tree->tris.push_back({ob.base_T_shape * v[static_cast<size_t>(f[0])],
                            ob.base_T_shape * v[static_cast<size_t>(f[1])],
                            ob.base_T_shape * v[static_cast<size_t>(f[2])]});
    }
    tree->order.resize(tree->tris.size());
    for (size_t i = 0; i < tree->order.size(); ++i) tree->order[i] = static_cast<int>(i);
    tree->build(0, static_cast<int>(tree->tris.size()));
    o.type = kMesh;
    o.mesh = tree;
    return o;
  }
  for (int k = 0; k < 3; ++k) o.h[k] = static_cast<float>(o.hd[k]);
  o.shape_T_base = ob.base_T_shape.inverse();
  const Eigen::Matrix3d rt = ob.base_T_shape.linear().transpose();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) o.rt[3 * r + c] = static_cast<float>(rt(r, c));
    o.t[r] = static_cast<float>(ob.base_T_shape.translation()[r]);
  }
  return o;
}

}  // namespace

struct SphereChecker::Impl {
  std::shared_ptr<const Model> model;
  std::vector<ObstacleData> all;     ///< one per scene obstacle
  std::vector<ObstacleData> active;  ///< those within reach
  Scratch scratch;
  KinematicsData kin;
  SphereCheckerStats stats;
  // focusAt's workspace
  std::vector<Eigen::Vector3d> focus_centres;
  std::vector<Eigen::Vector3d> focus_group_centres;
  std::vector<std::pair<double, std::pair<int, int>>> ranked;

  explicit Impl(std::shared_ptr<const Model> m) : model(std::move(m)), kin(*model->robot) {
    const size_t steps = model->steps.size(), spheres = model->spheres.size();
    scratch.pose.assign(steps * 12 * kW, 0.0f);
    scratch.bounds.assign(steps * 3 * kW, 0.0f);
    scratch.group_centres.assign(model->groups.size() * 3 * kW, 0.0f);
    scratch.centres.assign(spheres * 3 * kW, 0.0f);
    scratch.q.assign(static_cast<size_t>(model->robot->dof()) * kW, 0.0f);
  }

  /// Runs the kernel on `count` (<= lanes) configurations given by `column(i)`.
  template <class Column>
  void run(int lanes, int count, const Column& column, float clearance, bool scene_on, bool self,
           bool any, int32_t* flag) {
    const int dof = model->robot->dof();
    alignas(64) int32_t padding[kW];
    for (int l = 0; l < lanes; ++l) {
      const auto q = column(std::min(l, count - 1));
      if (q.size() != dof) model->robot->checkConfiguration(q);  // throws with the sizes
      for (int j = 0; j < dof; ++j)
        scratch.q[static_cast<size_t>(j * lanes + l)] = static_cast<float>(q[j]);
      padding[l] = l < count ? 0 : 1;
    }
    ++stats.batches;
    stats.configurations += count;
    if (lanes == 1) {
      kernelSingle(*model, active, scratch, clearance, scene_on, self, any, flag, padding);
    } else {
      kernelBlock(*model, active, scratch, clearance, scene_on, self, any, flag, padding);
    }
  }

  bool single(const Eigen::VectorXd& q, bool scene_on, bool self) {
    int32_t flag[1];
    run(
        1, 1, [&](int) -> const Eigen::VectorXd& { return q; }, 0.0f, scene_on, self, true, flag);
    return flag[0] != 0;
  }

  void spheresAt(const Eigen::VectorXd& q, std::vector<Eigen::Vector3d>& centres) {
    forwardKinematicsUnchecked(*model->robot, kin, q);
    centres.resize(model->spheres.size());
    for (size_t s = 0; s < model->spheres.size(); ++s) {
      const CollisionSphere& sp = model->spheres[s];
      centres[s] = kin.base_T_link[static_cast<size_t>(sp.body)] * sp.center_body;
    }
  }
};

SphereChecker::SphereChecker(const RobotModel& robot) : SphereChecker(robot, robotSpheres(robot)) {}

SphereChecker::SphereChecker(const RobotModel& robot, const std::vector<CollisionSphere>& spheres)
    : impl_(std::make_unique<Impl>(buildModel(robot, spheres))) {}

SphereChecker::SphereChecker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SphereChecker::~SphereChecker() = default;
SphereChecker::SphereChecker(SphereChecker&&) noexcept = default;
SphereChecker& SphereChecker::operator=(SphereChecker&&) noexcept = default;

std::unique_ptr<SphereChecker> SphereChecker::clone() const {
  auto impl = std::make_unique<Impl>(impl_->model);
  impl->all = impl_->all;
  impl->active = impl_->active;
  return std::unique_ptr<SphereChecker>(new SphereChecker(std::move(impl)));
}

const RobotModel& SphereChecker::robot() const { return *impl_->model->robot; }
const std::vector<CollisionSphere>& SphereChecker::spheres() const { return impl_->model->spheres; }
int SphereChecker::obstacleCount() const { return static_cast<int>(impl_->all.size()); }
int SphereChecker::activeObstacleCount() const { return static_cast<int>(impl_->active.size()); }
const KinematicsData& SphereChecker::kinematics() const { return impl_->kin; }
const SphereCheckerStats& SphereChecker::stats() const { return impl_->stats; }
void SphereChecker::resetStats() { impl_->stats = {}; }

void SphereChecker::setObstacles(const std::vector<Obstacle>& obstacles) {
  for (const Obstacle& o : obstacles) {
    if (o.attached()) {
      throw Error(
          "sphere checker: held body '" + o.name + "' (on link '" + o.attached_link +
          "') is not in the sphere model; check such scenes with Bullet (ScreenedChecker does)");
    }
  }
  std::vector<ObstacleData> all;
  for (size_t i = 0; i < obstacles.size(); ++i)
    all.push_back(makeObstacle(obstacles[i], static_cast<int>(i)));
  std::vector<ObstacleData> active;
  const Model& m = *impl_->model;
  for (const ObstacleData& o : all) {
    Eigen::Vector3d closest, normal;
    double d;
    if (o.type == kMesh) {
      const MeshTree::Node& root = o.mesh->nodes.front();
      d = std::sqrt(MeshTree::boxDistance2(root, m.reach_centre));
    } else {
      d = obstacleSdf(o, m.reach_centre, closest, normal);
    }
    if (d <= m.reach_m + 1e-3) active.push_back(o);
  }
  impl_->all = std::move(all);
  impl_->active = std::move(active);
}

bool SphereChecker::inCollision(const Eigen::VectorXd& q) { return impl_->single(q, true, true); }
bool SphereChecker::inSelfCollision(const Eigen::VectorXd& q) {
  return impl_->single(q, false, true);
}

int SphereChecker::flagConfigurations(const Eigen::MatrixXd& qs, std::vector<char>& flags,
                                      double clearance_m, bool include_self, bool stop_at_first,
                                      int lanes) {
  if (lanes != 1 && lanes != kLanes)
    throw Error("SphereChecker: lanes must be 1 or " + std::to_string(kLanes));
  const int n = static_cast<int>(qs.cols());
  flags.assign(static_cast<size_t>(n), 0);
  int evaluated = 0;
  alignas(64) int32_t flag[kW];
  for (int start = 0; start < n; start += lanes) {
    const int count = std::min(lanes, n - start);
    // Columns are read in place (no copies: this loop runs millions of times a second).
    impl_->run(
        lanes, count, [&](int i) { return qs.col(start + i); }, static_cast<float>(clearance_m),
        true, include_self, false, flag);
    bool any = false;
    for (int i = 0; i < count; ++i) {
      flags[static_cast<size_t>(start + i)] = flag[i] ? 1 : 0;
      any = any || flag[i];
    }
    evaluated += count;
    if (any && stop_at_first) break;
  }
  return evaluated;
}

bool SphereChecker::segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                double resolution_rad) {
  const int n = segmentSteps(a, b, resolution_rad);
  const std::vector<int> order = coarseToFineOrder(n);
  Eigen::MatrixXd block(a.size(), kW);
  alignas(64) int32_t flag[kW];
  for (size_t start = 0; start < order.size(); start += kW) {
    const int count = fillSegmentBlock(a, b, n, order, start, block);
    // A lone first configuration (n == 1) runs on the one-lane path.
    const int lanes = count == 1 ? 1 : kW;
    impl_->run(
        lanes, count, [&](int i) { return block.col(i); }, 0.0f, true, true, true, flag);
    for (int i = 0; i < count; ++i) {
      if (flag[i]) return false;
    }
  }
  return true;
}

BatchResult SphereChecker::checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                                      const BatchOptions& options) {
  BatchResult result;
  Eigen::MatrixXd qs(robot().dof(), static_cast<Eigen::Index>(configurations.size()));
  for (size_t i = 0; i < configurations.size(); ++i) {
    if (configurations[i].size() != robot().dof()) robot().checkConfiguration(configurations[i]);
    qs.col(static_cast<Eigen::Index>(i)) = configurations[i];
  }
  std::vector<char> flags;
  const int evaluated = flagConfigurations(qs, flags, options.clearance_m, options.include_self,
                                           options.stop_at_first);
  for (int i = 0; i < evaluated; ++i) {
    if (flags[static_cast<size_t>(i)]) {
      ++result.flagged_count;
      if (result.first_flagged < 0) result.first_flagged = i;
    }
  }
  result.checked =
      options.stop_at_first && result.first_flagged >= 0 ? result.first_flagged + 1 : evaluated;
  result.flagged.assign(flags.begin(), flags.begin() + result.checked);
  if (options.stop_at_first && result.first_flagged >= 0) result.flagged_count = 1;
  return result;
}

std::vector<Proximity> SphereChecker::nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                                bool include_self) {
  const Model& m = *impl_->model;
  std::vector<Eigen::Vector3d> centres;
  impl_->spheresAt(q, centres);
  // Each body's bounding-sphere centre, once: the scene loop and the self pairs both cull with it.
  std::vector<Eigen::Vector3d> bounds(m.steps.size());
  for (size_t si = 0; si < m.steps.size(); ++si) {
    const BodyStep& st = m.steps[si];
    bounds[si] = impl_->kin.base_T_link[static_cast<size_t>(st.link)] *
                 Eigen::Vector3d(st.bound_c[0], st.bound_c[1], st.bound_c[2]);
  }
  std::vector<Proximity> out;
  for (size_t si = 0; si < m.steps.size(); ++si) {
    const BodyStep& st = m.steps[si];
    if (st.sphere_begin == st.sphere_end) continue;
    const Eigen::Vector3d& bound_c = bounds[si];
    for (const ObstacleData& o : impl_->active) {
      Eigen::Vector3d closest, normal;
      if (o.type != kMesh && obstacleDistance(o, bound_c) - st.bound_r >= threshold_m) continue;
      Proximity best;
      best.distance_m = threshold_m;
      if (o.type == kMesh) {
        for (int s = st.sphere_begin; s < st.sphere_end; ++s) {
          const double r = m.spheres[static_cast<size_t>(s)].radius_m;
          const Eigen::Vector3d& c = centres[static_cast<size_t>(s)];
          Eigen::Vector3d p;
          if (!o.mesh->nearest(c, best.distance_m + r, p)) continue;
          const double len = (c - p).norm();
          const double d = len - r;
          if (d >= best.distance_m) continue;
          normal = len > 1e-12 ? Eigen::Vector3d((c - p) / len) : Eigen::Vector3d::UnitZ();
          best.distance_m = d;
          best.link = st.link;
          best.obstacle = o.source;
          best.point_on_link_base = c - normal * r;
          best.point_on_other_base = p;
          best.normal_base = normal;
        }
      } else {
        // Distances only in the loop; the witness of the nearest sphere once.
        int nearest = -1;
        for (int s = st.sphere_begin; s < st.sphere_end; ++s) {
          const double d = obstacleDistance(o, centres[static_cast<size_t>(s)]) -
                           m.spheres[static_cast<size_t>(s)].radius_m;
          if (d >= best.distance_m) continue;
          best.distance_m = d;
          nearest = s;
        }
        if (nearest >= 0) {
          const double r = m.spheres[static_cast<size_t>(nearest)].radius_m;
          const Eigen::Vector3d& c = centres[static_cast<size_t>(nearest)];
          best.distance_m = obstacleSdf(o, c, closest, normal) - r;
          best.link = st.link;
          best.obstacle = o.source;
          best.point_on_link_base = c - normal * r;
          best.point_on_other_base = closest;
          best.normal_base = normal;
        }
      }
      if (best.link >= 0) out.push_back(best);
    }
  }
  if (!include_self) return out;
  for (const SelfPair& pair : m.self_pairs) {
    const BodyStep& a = m.steps[static_cast<size_t>(pair.a)];
    const BodyStep& b = m.steps[static_cast<size_t>(pair.b)];
    // Body-level cull: the bounding spheres contain every sphere of their body, so bodies whose
    // bounds are the threshold apart have no sphere pair within it (most pairs, most of the time).
    const double apart =
        (bounds[static_cast<size_t>(pair.a)] - bounds[static_cast<size_t>(pair.b)]).norm();
    if (apart - static_cast<double>(a.bound_r) - static_cast<double>(b.bound_r) >= threshold_m)
      continue;
    Proximity best;
    best.distance_m = threshold_m;
    for (int i = a.sphere_begin; i < a.sphere_end; ++i) {
      for (int j = b.sphere_begin; j < b.sphere_end; ++j) {
        const Eigen::Vector3d d = centres[static_cast<size_t>(i)] - centres[static_cast<size_t>(j)];
        const double ri = m.spheres[static_cast<size_t>(i)].radius_m,
                     rj = m.spheres[static_cast<size_t>(j)].radius_m;
        const double len = d.norm(), dist = len - ri - rj;
        if (dist >= best.distance_m) continue;
        const Eigen::Vector3d n = len > 1e-12 ? Eigen::Vector3d(d / len) : Eigen::Vector3d::UnitZ();
        best.distance_m = dist;
        best.link = std::min(a.link, b.link);
        best.other_link = std::max(a.link, b.link);
        // The normal points from the other body towards `link`.
        const bool a_is_link = a.link < b.link;
        best.normal_base = a_is_link ? n : Eigen::Vector3d(-n);
        best.point_on_link_base = a_is_link
                                      ? Eigen::Vector3d(centres[static_cast<size_t>(i)] - n * ri)
                                      : Eigen::Vector3d(centres[static_cast<size_t>(j)] + n * rj);
        best.point_on_other_base = a_is_link
                                       ? Eigen::Vector3d(centres[static_cast<size_t>(j)] + n * rj)
                                       : Eigen::Vector3d(centres[static_cast<size_t>(i)] - n * ri);
      }
    }
    if (best.link >= 0) out.push_back(best);
  }
  return out;
}

void SphereChecker::focusAt(const Eigen::VectorXd& q, double clearance_m, bool scene, bool self,
                            CollisionFocus& focus) {
  const Model& m = *impl_->model;
  focus.clear();
  if (q.size() != m.robot->dof()) m.robot->checkConfiguration(q);
  std::vector<Eigen::Vector3d>& centres = impl_->focus_centres;
  impl_->spheresAt(q, centres);
  // The groups' bounding spheres (padded for float rounding like the bodies'), the middle level
  // of the hierarchy: a group out of reach skips its spheres.
  std::vector<Eigen::Vector3d>& groupCentres = impl_->focus_group_centres;
  groupCentres.resize(m.groups.size());
  for (const BodyStep& st : m.steps) {
    const Eigen::Isometry3d& pose = impl_->kin.base_T_link[static_cast<size_t>(st.link)];
    for (int g = st.group_begin; g < st.group_end; ++g) {
      const SphereGroup& group = m.groups[static_cast<size_t>(g)];
      groupCentres[static_cast<size_t>(g)] =
          pose * Eigen::Vector3d(group.bound_c[0], group.bound_c[1], group.bound_c[2]);
    }
  }
  auto& ranked = impl_->ranked;
  // Deepest first: the likeliest contact is what Bullet tests first, and it stops there. Ties
  // (and the bare bodies, ranked first) in index order, so the focus is deterministic.
  auto emit = [&](std::vector<std::pair<int, int>>& out) {
    std::sort(ranked.begin(), ranked.end());
    for (const auto& r : ranked) out.push_back(r.second);
    ranked.clear();
  };
  constexpr double kAlways = -std::numeric_limits<double>::infinity();
  auto boundCentre = [&](const BodyStep& st) {
    return Eigen::Vector3d(impl_->kin.base_T_link[static_cast<size_t>(st.link)] *
                           Eigen::Vector3d(st.bound_c[0], st.bound_c[1], st.bound_c[2]));
  };
  if (scene) {
    const double reach = clearance_m + kFocusPad_m;
    ranked.clear();
    for (const BodyStep& st : m.steps) {
      if (st.sphere_begin == st.sphere_end) continue;
      // The bound holds every sphere of the body (its radius is padded for the float centre).
      const Eigen::Vector3d bound = boundCentre(st);
      const double bound_r = static_cast<double>(st.bound_r);
      for (const ObstacleData& o : impl_->active) {
        double nearest = std::numeric_limits<double>::infinity();
        if (o.type == kMesh) {
          if (!o.mesh->within(bound, bound_r + reach)) continue;
          for (int s = st.sphere_begin; s < st.sphere_end; ++s) {
            const double r = m.spheres[static_cast<size_t>(s)].radius_m;
            const Eigen::Vector3d& c = centres[static_cast<size_t>(s)];
            Eigen::Vector3d p;
            if (o.mesh->nearest(c, r + reach, p)) nearest = std::min(nearest, (c - p).norm() - r);
          }
        } else {
          if (obstacleDistance(o, bound) - bound_r >= reach) continue;
          for (int g = st.group_begin; g < st.group_end; ++g) {
            const SphereGroup& group = m.groups[static_cast<size_t>(g)];
            if (obstacleDistance(o, groupCentres[static_cast<size_t>(g)]) -
                    static_cast<double>(group.bound_r) >=
                reach)
              continue;  // none of its spheres comes within reach
            for (int s = group.sphere_begin; s < group.sphere_end; ++s) {
              nearest = std::min(nearest, obstacleDistance(o, centres[static_cast<size_t>(s)]) -
                                              m.spheres[static_cast<size_t>(s)].radius_m);
            }
          }
        }
        if (nearest < reach) ranked.push_back({nearest, {st.link, o.source}});
      }
    }
    for (int body : m.bare_bodies) {
      for (const ObstacleData& o : impl_->all) ranked.push_back({kAlways, {body, o.source}});
    }
    emit(focus.scene_pairs);
  }
  if (self) {
    ranked.clear();
    for (const SelfPair& pair : m.self_pairs) {
      const BodyStep& a = m.steps[static_cast<size_t>(pair.a)];
      const BodyStep& b = m.steps[static_cast<size_t>(pair.b)];
      if ((boundCentre(a) - boundCentre(b)).norm() - static_cast<double>(a.bound_r) -
              static_cast<double>(b.bound_r) >=
          kFocusPad_m)
        continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (int ga = a.group_begin; ga < a.group_end; ++ga) {
        const SphereGroup& group_a = m.groups[static_cast<size_t>(ga)];
        for (int gb = b.group_begin; gb < b.group_end; ++gb) {
          const SphereGroup& group_b = m.groups[static_cast<size_t>(gb)];
          if ((groupCentres[static_cast<size_t>(ga)] - groupCentres[static_cast<size_t>(gb)])
                      .norm() -
                  static_cast<double>(group_a.bound_r) - static_cast<double>(group_b.bound_r) >=
              kFocusPad_m)
            continue;  // no sphere pair of these two groups comes within the pad
          for (int i = group_a.sphere_begin; i < group_a.sphere_end; ++i) {
            for (int j = group_b.sphere_begin; j < group_b.sphere_end; ++j) {
              nearest = std::min(
                  nearest,
                  (centres[static_cast<size_t>(i)] - centres[static_cast<size_t>(j)]).norm() -
                      m.spheres[static_cast<size_t>(i)].radius_m -
                      m.spheres[static_cast<size_t>(j)].radius_m);
            }
          }
        }
      }
      if (nearest < kFocusPad_m) ranked.push_back({nearest, {a.link, b.link}});
    }
    for (const auto& pair : m.bare_self_pairs) ranked.push_back({kAlways, pair});
    emit(focus.self_pairs);
  }
}

SignedDistance SphereChecker::sceneDistance(const Eigen::VectorXd& q, double threshold_m) {
  SignedDistance out;
  out.distance_m = threshold_m;
  for (const Proximity& p : nearPairs(q, threshold_m, false)) {
    if (p.distance_m < out.distance_m) {
      out.distance_m = p.distance_m;
      out.beyond_threshold = false;
      out.nearest = p;
    }
  }
  return out;
}

// ---- ScreenedChecker ----

ScreenedChecker::ScreenedChecker(const RobotModel& robot)
    : spheres_(std::make_unique<SphereChecker>(robot)),
      bullet_(std::make_unique<CollisionWorld>(robot)),
      kin_(robot) {}

ScreenedChecker::ScreenedChecker(std::unique_ptr<SphereChecker> spheres,
                                 std::unique_ptr<CollisionWorld> bullet)
    : spheres_(std::move(spheres)), bullet_(std::move(bullet)), kin_(spheres_->robot()) {}

ScreenedChecker::~ScreenedChecker() = default;

std::unique_ptr<CollisionChecker> ScreenedChecker::cloneChecker() const {
  auto copy = std::make_unique<ScreenedChecker>(spheres_->clone(), bullet_->clone());
  copy->bullet_only_ = bullet_only_;
  return copy;
}

const RobotModel& ScreenedChecker::robot() const { return spheres_->robot(); }
const KinematicsData& ScreenedChecker::kinematics() const {
  return kin_from_bullet_ ? bullet_->kinematics() : kin_;
}

void ScreenedChecker::setObstacles(const std::vector<Obstacle>& obstacles) {
  // The sphere model has no held bodies: a scene with one is answered by Bullet alone.
  std::vector<Obstacle> fixed;
  for (const Obstacle& o : obstacles) {
    if (!o.attached()) fixed.push_back(o);
  }
  bullet_only_ = fixed.size() != obstacles.size();
  spheres_->setObstacles(fixed);
  bullet_->setObstacles(obstacles);
}

bool ScreenedChecker::confirm(const Eigen::VectorXd& q, const BatchOptions& options) {
  ++stats_.flagged;
  spheres_->focusAt(q, options.clearance_m, true, options.include_self, focus_);
  stats_.pairs_to_bullet += static_cast<int64_t>(focus_.size());
  const int64_t settled_before = bullet_->pairsSettledByAxis();
  // focusAt left the spheres' kinematics at q: Bullet poses its pieces from the same links.
  const bool hit = bullet_->inCollisionAmong(spheres_->kinematics(), focus_, options.clearance_m);
  stats_.pairs_settled_by_axis += bullet_->pairsSettledByAxis() - settled_before;
  if (!hit) ++stats_.cleared;
  return hit;
}

bool ScreenedChecker::inCollision(const Eigen::VectorXd& q) {
  ++stats_.configurations;
  if (bullet_only_) return bullet_->inCollision(q);
  return spheres_->inCollision(q) && confirm(q, BatchOptions{});
}

bool ScreenedChecker::inSelfCollision(const Eigen::VectorXd& q) {
  ++stats_.configurations;
  if (bullet_only_) return bullet_->inSelfCollision(q);
  if (!spheres_->inSelfCollision(q)) return false;
  ++stats_.flagged;
  spheres_->focusAt(q, 0.0, false, true, focus_);
  stats_.pairs_to_bullet += static_cast<int64_t>(focus_.size());
  const bool hit = bullet_->inCollisionAmong(q, focus_);
  if (!hit) ++stats_.cleared;
  return hit;
}

SignedDistance ScreenedChecker::sceneDistance(const Eigen::VectorXd& q, double threshold_m) {
  if (bullet_only_) {
    kin_from_bullet_ = true;
    return bullet_->sceneDistance(q, threshold_m);
  }
  // The spheres contain the exact geometry, so nothing beyond the threshold for them is within it
  // for Bullet; only then is Bullet asked. The slack covers GJK's own tolerance.
  if (spheres_->sceneDistance(q, threshold_m + kDistanceSlack_m).beyond_threshold) {
    // kinematics() is the last distance query's, Bullet asked or not (the contract test).
    forwardKinematicsUnchecked(robot(), kin_, q);
    kin_from_bullet_ = false;
    SignedDistance none;
    none.distance_m = threshold_m;
    return none;
  }
  ++stats_.distance_queries_to_bullet;
  kin_from_bullet_ = true;
  return bullet_->sceneDistance(q, threshold_m);
}

std::vector<Proximity> ScreenedChecker::nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                                  bool include_self) {
  if (bullet_only_) {
    kin_from_bullet_ = true;
    return bullet_->nearPairs(q, threshold_m, include_self);
  }
  if (spheres_->nearPairs(q, threshold_m + kDistanceSlack_m, include_self).empty()) {
    forwardKinematicsUnchecked(robot(), kin_, q);  // witnesses refer to q even when there are none
    kin_from_bullet_ = false;
    return {};
  }
  ++stats_.distance_queries_to_bullet;
  kin_from_bullet_ = true;
  return bullet_->nearPairs(q, threshold_m, include_self);
}

bool ScreenedChecker::segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                  double resolution_rad) {
  if (bullet_only_) return bullet_->segmentFree(a, b, resolution_rad);
  const int n = segmentSteps(a, b, resolution_rad);
  const std::vector<int> order = coarseToFineOrder(n);
  Eigen::MatrixXd block(a.size(), SphereChecker::kLanes);
  std::vector<char> flags;
  for (size_t start = 0; start < order.size(); start += SphereChecker::kLanes) {
    const int count = fillSegmentBlock(a, b, n, order, start, block);
    const Eigen::MatrixXd configurations = block.leftCols(count);
    spheres_->flagConfigurations(configurations, flags, 0.0, true, false,
                                 count == 1 ? 1 : SphereChecker::kLanes);
    stats_.configurations += count;
    for (int i = 0; i < count; ++i) {
      if (flags[static_cast<size_t>(i)] && confirm(configurations.col(i), BatchOptions{}))
        return false;
    }
  }
  return true;
}

BatchResult ScreenedChecker::checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                                        const BatchOptions& options) {
  if (bullet_only_) {
    stats_.configurations += static_cast<int64_t>(configurations.size());
    return bullet_->checkBatch(configurations, options);
  }
  BatchResult result;
  const int n = static_cast<int>(configurations.size());
  Eigen::MatrixXd block(robot().dof(), SphereChecker::kLanes);
  std::vector<char> flags;
  for (int start = 0; start < n; start += SphereChecker::kLanes) {
    const int count = std::min(SphereChecker::kLanes, n - start);
    for (int i = 0; i < count; ++i) {
      const Eigen::VectorXd& q = configurations[static_cast<size_t>(start + i)];
      if (q.size() != robot().dof()) robot().checkConfiguration(q);
      block.col(i) = q;
    }
    spheres_->flagConfigurations(block.leftCols(count), flags, options.clearance_m,
                                 options.include_self, false,
                                 count == 1 ? 1 : SphereChecker::kLanes);
    for (int i = 0; i < count; ++i) {
      ++stats_.configurations;
      ++result.checked;
      const bool hit = flags[static_cast<size_t>(i)] &&
                       confirm(configurations[static_cast<size_t>(start + i)], options);
      result.flagged.push_back(hit ? 1 : 0);
      if (!hit) continue;
      ++result.flagged_count;
      if (result.first_flagged < 0) result.first_flagged = start + i;
      if (options.stop_at_first) return result;
    }
  }
  return result;
}

std::unique_ptr<CollisionChecker> makeChecker(CheckerKind kind, const RobotModel& robot) {
  if (kind == CheckerKind::Bullet) return std::make_unique<CollisionWorld>(robot);
  return std::make_unique<ScreenedChecker>(robot);
}

}  // namespace fmp
