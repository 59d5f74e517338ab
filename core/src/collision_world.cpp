// CollisionWorld: Bullet shapes, AABB prefilter and GJK/EPA signed distances per pair.
#include "fmp/core/collision_world.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btBvhTriangleMeshShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btTriangleCallback.h>
#include <BulletCollision/CollisionShapes/btTriangleMesh.h>
#include <BulletCollision/CollisionShapes/btTriangleShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpa2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>

#include "bullet_convert.h"
#include "fmp/core/error.h"

namespace fmp {
namespace {

/// Immutable Bullet data for one shape, shared read-only between clones. Members are declared
/// in dependency order: the BVH shape points into `triangles`, so it is destroyed first.
struct BulletShape {
  std::unique_ptr<btTriangleMesh> triangles;
  std::unique_ptr<btCollisionShape> shape;
  /// Radius Bullet keeps as margin (spheres, capsules); GJK runs on the core without it.
  double core_margin{0.0};
  bool concave{false};

  const btConvexShape* convex() const { return static_cast<const btConvexShape*>(shape.get()); }
};

std::shared_ptr<const BulletShape> makeShape(const Shape& shape, bool robot_link,
                                             const std::string& name) {
  auto out = std::make_shared<BulletShape>();
  if (const auto* box = std::get_if<Box>(&shape)) {
    if (!(box->size_m.minCoeff() > 0)) throw Error(name + ": box size must be > 0");
    out->shape = std::make_unique<btBoxShape>(toBullet(Eigen::Vector3d(box->size_m / 2)));
    out->shape->setMargin(0);
  } else if (const auto* cyl = std::get_if<Cylinder>(&shape)) {
    if (!(cyl->radius_m > 0 && cyl->length_m > 0))
      throw Error(name + ": cylinder radius and length must be > 0");
    out->shape = std::make_unique<btCylinderShapeZ>(
        btVector3(cyl->radius_m, cyl->radius_m, cyl->length_m / 2));
    out->shape->setMargin(0);
  } else if (const auto* sph = std::get_if<Sphere>(&shape)) {
    if (!(sph->radius_m > 0)) throw Error(name + ": sphere radius must be > 0");
    out->shape = std::make_unique<btSphereShape>(sph->radius_m);  // radius is the margin
    out->core_margin = sph->radius_m;
  } else if (const auto* cap = std::get_if<Capsule>(&shape)) {
    if (!(cap->radius_m > 0 && cap->length_m >= 0))
      throw Error(name + ": capsule radius must be > 0 and length >= 0");
    out->shape = std::make_unique<btCapsuleShapeZ>(cap->radius_m, cap->length_m);
    out->core_margin = cap->radius_m;
  } else {
    const auto& mesh = std::get<Mesh>(shape);
    if (!mesh.mesh || mesh.mesh->faces.empty()) throw Error(name + ": mesh is empty");
    if (robot_link) {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Eigen::Vector3d& v : mesh.mesh->vertices) hull->addPoint(toBullet(v), false);
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      hull->setMargin(0);
      out->shape = std::move(hull);
    } else {
      out->triangles = std::make_unique<btTriangleMesh>(true, false);
      const auto& v = mesh.mesh->vertices;
      for (const Eigen::Vector3i& f : mesh.mesh->faces) {
        for (int k = 0; k < 3; ++k) {
          if (f[k] < 0 || static_cast<size_t>(f[k]) >= v.size()) {
            throw Error(name + ": mesh face index " + std::to_string(f[k]) + " out of range");
          }
        }
        out->triangles->addTriangle(toBullet(v[static_cast<size_t>(f[0])]),
                                    toBullet(v[static_cast<size_t>(f[1])]),
                                    toBullet(v[static_cast<size_t>(f[2])]), false);
      }
      out->shape = std::make_unique<btBvhTriangleMeshShape>(out->triangles.get(), true, true);
      out->shape->setMargin(0);
      out->concave = true;
    }
  }
  return out;
}

struct RobotElement {
  int link{-1};
  int body{-1};
  int attached{-1};  ///< index in Impl::attached for a held body, -1 for the robot's own geometry
  std::shared_ptr<const BulletShape> shape;
  btTransform link_T_shape;
};

struct ObstacleEntry {
  Obstacle description;
  std::vector<char> allowed;  ///< per robot element: 1 when its link may touch this obstacle
  std::shared_ptr<const BulletShape> shape;
  btTransform base_T_shape;
  btTransform shape_T_base;
  btVector3 aabb_min, aabb_max;
};

/// Signed distance of one convex pair; witnesses on the true surfaces (margins added back).
struct PairResult {
  double distance{std::numeric_limits<double>::infinity()};
  btVector3 point_a{0, 0, 0}, point_b{0, 0, 0};
  btVector3 normal{0, 0, 1};  ///< from b towards a
};

/// With `need_depth` false, overlapping cores return at once as contact (-margins) without
/// running EPA: boolean queries only need the sign.
PairResult convexDistance(const btConvexShape* a, double margin_a, const btTransform& ta,
                          const btConvexShape* b, double margin_b, const btTransform& tb,
                          bool need_depth = true) {
  PairResult out;
  btVector3 guess = ta.getOrigin() - tb.getOrigin();
  if (guess.length2() < 1e-18) guess = btVector3(1, 0, 0);
  btGjkEpaSolver2::sResults r;
  double core = 0.0;
  if (btGjkEpaSolver2::Distance(a, ta, b, tb, guess, r)) {
    core = r.distance;
  } else if (!need_depth && r.status == btGjkEpaSolver2::sResults::Penetrating) {
    out.distance = -(margin_a + margin_b) - 1e-12;
    return out;
  } else if (btGjkEpaSolver2::Penetration(a, ta, b, tb, guess, r, false)) {
    core = r.distance;  // negative depth
  } else {
    // GJK/EPA failed: the cores touch. Report contact (conservative).
    out.distance = -(margin_a + margin_b);
    out.point_a = ta.getOrigin();
    out.point_b = tb.getOrigin();
    out.normal = guess.normalized();
    return out;
  }
  // gjkepa2 reports the normal in shape a's local frame; the witnesses are in world frame.
  btVector3 normal = ta.getBasis() * r.normal;
  if (normal.length2() < 1e-18 || !std::isfinite(normal.length2())) normal = guess.normalized();
  normal.normalize();
  out.distance = core - margin_a - margin_b;
  out.normal = normal;
  out.point_a = r.witnesses[0] - normal * margin_a;
  out.point_b = r.witnesses[1] + normal * margin_b;
  return out;
}

/// The gap between two convex shapes along the unit axis `n` (pointing from b towards a):
/// min over a of n·x minus max over b of n·x, margins taken off, from each shape's support point
/// (what GJK itself asks the shapes). A positive gap proves the shapes apart by at least that
/// much; it never exceeds the true distance.
double gapAlong(const btConvexShape* a, double margin_a, const btTransform& ta,
                const btConvexShape* b, double margin_b, const btTransform& tb,
                const btVector3& n) {
  const btVector3 on_a = ta * a->localGetSupportVertexWithoutMarginNonVirtual(-n * ta.getBasis());
  const btVector3 on_b = tb * b->localGetSupportVertexWithoutMarginNonVirtual(n * tb.getBasis());
  return n.dot(on_a) - n.dot(on_b) - margin_a - margin_b;
}

/// Below this a cached axis's gap is not trusted as a proof (rounding), and GJK decides.
constexpr double kAxisGapMin_m = 1e-9;

/// Nearest triangle of a BVH mesh to a convex robot element, within the query box.
class TriangleScan : public btTriangleCallback {
 public:
  TriangleScan(const btConvexShape* robot, double robot_margin, const btTransform& base_T_robot,
               const btTransform& base_T_mesh, bool stop_at_contact)
      : robot_(robot),
        margin_(robot_margin),
        robot_tf_(base_T_robot),
        mesh_tf_(base_T_mesh),
        stop_at_contact_(stop_at_contact) {}

  void processTriangle(btVector3* tri, int, int) override {
    if (stop_at_contact_ && best_.distance <= 0) return;
    btTriangleShape triangle(tri[0], tri[1], tri[2]);
    triangle.setMargin(0);
    const PairResult r =
        convexDistance(robot_, margin_, robot_tf_, &triangle, 0.0, mesh_tf_, !stop_at_contact_);
    if (r.distance < best_.distance) best_ = r;
  }
  const PairResult& best() const { return best_; }

 private:
  const btConvexShape* robot_;
  double margin_;
  btTransform robot_tf_, mesh_tf_;
  bool stop_at_contact_;
  PairResult best_;
};

bool overlaps(const btVector3& amin, const btVector3& amax, const btVector3& bmin,
              const btVector3& bmax, double pad) {
  return amin.x() <= bmax.x() + pad && bmin.x() <= amax.x() + pad && amin.y() <= bmax.y() + pad &&
         bmin.y() <= amax.y() + pad && amin.z() <= bmax.z() + pad && bmin.z() <= amax.z() + pad;
}

}  // namespace

double obstacleDistance(const Obstacle& a, const Obstacle& b) {
  if (std::holds_alternative<Mesh>(a.shape) || std::holds_alternative<Mesh>(b.shape)) {
    throw Error("obstacleDistance: '" + a.name + "' / '" + b.name + "': meshes are not supported");
  }
  const auto sa = makeShape(a.shape, false, "obstacle '" + a.name + "'");
  const auto sb = makeShape(b.shape, false, "obstacle '" + b.name + "'");
  return convexDistance(sa->convex(), sa->core_margin, toBullet(a.base_T_shape), sb->convex(),
                        sb->core_margin, toBullet(b.base_T_shape))
      .distance;
}

struct CollisionWorld::Impl {
  const RobotModel* robot;
  std::vector<RobotElement> elements;
  std::vector<std::pair<int, int>> self_pairs;         ///< enabled element pairs
  std::vector<std::pair<int, int>> nonadjacent_pairs;  ///< every non-adjacent element pair
  std::vector<ObstacleEntry> obstacles;
  std::vector<Obstacle> attached;  ///< held bodies: elements past `robot_elements`
  size_t robot_elements{0};
  size_t robot_self_pairs{0};
  KinematicsData kin;
  std::vector<btTransform> element_tf;
  std::vector<btVector3> element_min, element_max;
  // Focused queries (`inCollisionAmong`): the robot's elements of each body, which body pairs the
  // whole-robot queries check, and which bodies are posed for the current query.
  std::vector<std::vector<int>> body_elements;  ///< link index -> robot element indices
  std::vector<char> body_pair_checked;          ///< links x links: 1 when in `self_pairs`
  std::vector<uint64_t> body_posed;             ///< link index -> query stamp it was posed for
  uint64_t query_stamp{0};
  /// Focused queries' separating axes: per convex pair the last normal GJK found between them,
  /// in the first element's frame (it turns with that link), zero until GJK separated them.
  /// Consecutive confirmations (along a motion, around a tree node) are near each other, so the
  /// last axis usually still separates the pair and two support points settle it instead of GJK.
  /// Self pairs at i * elements + j (i < j), scene pairs at elements² + i * obstacles + o.
  std::vector<btVector3> axis_cache;
  int64_t axis_settled{0};  ///< focused pairs a cached axis proved apart (no GJK)

  explicit Impl(const RobotModel& model) : robot(&model), kin(model) {
    const auto& links = model.links();
    for (size_t l = 0; l < links.size(); ++l) {
      for (size_t c = 0; c < links[l].collision.size(); ++c) {
        const PlacedShape& placed = links[l].collision[c];
        RobotElement e;
        e.link = static_cast<int>(l);
        e.body = links[l].body;
        e.shape = makeShape(
            placed.shape, true,
            model.source() + ": link '" + links[l].name + "' collision " + std::to_string(c));
        e.link_T_shape = toBullet(placed.parent_T_shape);
        elements.push_back(std::move(e));
      }
    }
    for (size_t i = 0; i < elements.size(); ++i) {
      for (size_t j = i + 1; j < elements.size(); ++j) {
        const int a = elements[i].body, b = elements[j].body;
        if (a == b || model.adjacent(a, b)) continue;
        nonadjacent_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
        if (!model.collisionDisabled(a, b))
          self_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
      }
    }
    robot_elements = elements.size();
    robot_self_pairs = self_pairs.size();
    const size_t n_links = links.size();
    body_elements.resize(n_links);
    for (size_t i = 0; i < elements.size(); ++i)
      body_elements[static_cast<size_t>(elements[i].body)].push_back(static_cast<int>(i));
    body_pair_checked.assign(n_links * n_links, 0);
    for (const auto& [i, j] : self_pairs) {
      const size_t a = static_cast<size_t>(elements[static_cast<size_t>(i)].body),
                   b = static_cast<size_t>(elements[static_cast<size_t>(j)].body);
      body_pair_checked[a * n_links + b] = body_pair_checked[b * n_links + a] = 1;
    }
    body_posed.assign(n_links, 0);
    element_tf.resize(elements.size());
    element_min.resize(elements.size());
    element_max.resize(elements.size());
  }

  /// A held body becomes robot geometry on its link: it meets the scene, and every robot body
  /// but its own and its touch links'.
  void attach(const Obstacle& o) {
    const int link = robot->findLink(o.attached_link);
    if (link < 0) {
      throw Error("attached body '" + o.name + "': link '" + o.attached_link +
                  "' is not a link of robot '" + robot->name() + "'");
    }
    std::vector<int> touch{robot->links()[static_cast<size_t>(link)].body};
    for (const std::string& name : o.allowed_links) {
      const int l = robot->findLink(name);
      if (l < 0)
        throw Error("attached body '" + o.name + "': touch link '" + name +
                    "' is not a link of robot '" + robot->name() + "'");
      touch.push_back(robot->links()[static_cast<size_t>(l)].body);
    }
    RobotElement e;
    e.link = link;
    e.body = robot->links()[static_cast<size_t>(link)].body;
    e.attached = static_cast<int>(attached.size());
    e.shape =
        makeShape(o.shape, true, "attached body '" + o.name + "' (" + shapeKind(o.shape) + ")");
    e.link_T_shape = toBullet(o.base_T_shape);
    const int index = static_cast<int>(elements.size());
    for (size_t j = 0; j < robot_elements; ++j) {
      if (std::find(touch.begin(), touch.end(), elements[j].body) == touch.end())
        self_pairs.emplace_back(static_cast<int>(j), index);
    }
    elements.push_back(std::move(e));
    attached.push_back(o);
    element_tf.resize(elements.size());
    element_min.resize(elements.size());
    element_max.resize(elements.size());
  }

  void detachAll() {
    elements.resize(robot_elements);
    self_pairs.resize(robot_self_pairs);
    attached.clear();
  }

  void update(const Eigen::VectorXd& q) {
    forwardKinematics(*robot, kin, q);
    for (size_t i = 0; i < elements.size(); ++i) poseElement(i);
  }

  /// Element i's transform and box at the link poses in `kin`.
  void poseElement(size_t i) {
    const RobotElement& e = elements[i];
    element_tf[i] = toBullet(kin.base_T_link[static_cast<size_t>(e.link)]) * e.link_T_shape;
    e.shape->shape->getAabb(element_tf[i], element_min[i], element_max[i]);
  }

  /// Poses a body's elements once per focused query.
  void poseBody(int body) {
    uint64_t& stamp = body_posed[static_cast<size_t>(body)];
    if (stamp == query_stamp) return;
    stamp = query_stamp;
    for (int i : body_elements[static_cast<size_t>(body)]) poseElement(static_cast<size_t>(i));
  }

  /// Element vs obstacle, only when their boxes are within `pad`.
  PairResult elementObstacle(size_t i, const ObstacleEntry& o, double pad,
                             bool stop_at_contact) const {
    const RobotElement& e = elements[i];
    if (i < o.allowed.size() && o.allowed[i])
      return {};  // held bodies (past the robot's elements) have no allowance
    if (!overlaps(element_min[i], element_max[i], o.aabb_min, o.aabb_max, pad)) return {};
    if (!o.shape->concave) {
      if (e.shape->shape->getShapeType() == SPHERE_SHAPE_PROXYTYPE &&
          o.shape->shape->getShapeType() == SPHERE_SHAPE_PROXYTYPE) {
        PairResult r;
        const btVector3 d = element_tf[i].getOrigin() - o.base_T_shape.getOrigin();
        const double len = d.length();
        r.normal = len > 1e-12 ? d / len : btVector3(0, 0, 1);
        r.distance = len - e.shape->core_margin - o.shape->core_margin;
        r.point_a = element_tf[i].getOrigin() - r.normal * e.shape->core_margin;
        r.point_b = o.base_T_shape.getOrigin() + r.normal * o.shape->core_margin;
        return r;
      }
      return convexDistance(e.shape->convex(), e.shape->core_margin, element_tf[i],
                            o.shape->convex(), o.shape->core_margin, o.base_T_shape,
                            !stop_at_contact);
    }
    btVector3 lmin, lmax;
    e.shape->shape->getAabb(o.shape_T_base * element_tf[i], lmin, lmax);
    const btVector3 padv(pad, pad, pad);
    lmin -= padv;
    lmax += padv;
    TriangleScan scan(e.shape->convex(), e.shape->core_margin, element_tf[i], o.base_T_shape,
                      stop_at_contact);
    static_cast<const btBvhTriangleMeshShape*>(o.shape->shape.get())
        ->processAllTriangles(&scan, lmin, lmax);
    return scan.best();
  }

  PairResult elementPair(int i, int j, double pad, bool need_depth = true) const {
    const size_t a = static_cast<size_t>(i), b = static_cast<size_t>(j);
    if (!overlaps(element_min[a], element_max[a], element_min[b], element_max[b], pad)) return {};
    return convexDistance(elements[a].shape->convex(), elements[a].shape->core_margin,
                          element_tf[a], elements[b].shape->convex(),
                          elements[b].shape->core_margin, element_tf[b], need_depth);
  }

  /// A pair's slot in `axis_cache` (sized here for the current elements and obstacles): self
  /// pairs (i < j) at i * elements + j, scene pairs (i, obstacle j) after them.
  size_t axisSlot(size_t i, size_t j, bool scene) {
    const size_t e = elements.size();
    const size_t need = e * e + e * obstacles.size();
    if (axis_cache.size() != need) axis_cache.assign(need, btVector3(0, 0, 0));
    return scene ? e * e + i * obstacles.size() + j : i * e + j;
  }

  /// True when the cached axis of robot element `a` and convex shape `b` (at `tb`) proves them
  /// more than `clearance_m` apart; otherwise runs `exact` (GJK, as the whole-robot queries do),
  /// caches the normal of a separated result and returns false.
  template <class Exact>
  bool apartByCachedAxis(size_t slot, size_t a, const BulletShape& b, const btTransform& tb,
                         double clearance_m, Exact exact, PairResult& result) {
    btVector3& axis = axis_cache[slot];
    const btTransform& ta = element_tf[a];
    if (axis.length2() > 0.5) {
      const btVector3 n = ta.getBasis() * axis;
      const BulletShape& sa = *elements[a].shape;
      if (gapAlong(sa.convex(), sa.core_margin, ta, b.convex(), b.core_margin, tb, n) >
          clearance_m + kAxisGapMin_m) {
        ++axis_settled;
        return true;
      }
    }
    result = exact();
    if (result.distance > 0 && std::isfinite(result.distance)) {
      axis = ta.getBasis().transpose() * result.normal;
      if (!(axis.length2() > 0.5)) axis.setZero();
    }
    return false;
  }

  bool sceneContact() const {
    for (size_t i = 0; i < elements.size(); ++i) {
      for (const ObstacleEntry& o : obstacles) {
        if (elementObstacle(i, o, 0.0, true).distance <= 0) return true;
      }
    }
    return false;
  }

  bool selfContact() const {
    for (const auto& [i, j] : self_pairs) {
      if (elementPair(i, j, 0.0, false).distance <= 0) return true;
    }
    return false;
  }

  Proximity toProximity(size_t element, const PairResult& r) const {
    Proximity p;
    p.link = elements[element].body;
    p.distance_m = r.distance;
    p.point_on_link_base = toEigen(r.point_a);
    p.point_on_other_base = toEigen(r.point_b);
    p.normal_base = toEigen(r.normal);
    return p;
  }
};

CollisionWorld::CollisionWorld(const RobotModel& robot) : impl_(std::make_unique<Impl>(robot)) {}
CollisionWorld::CollisionWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

std::unique_ptr<CollisionWorld> CollisionWorld::clone() const {
  return std::unique_ptr<CollisionWorld>(new CollisionWorld(std::make_unique<Impl>(*impl_)));
}

const RobotModel& CollisionWorld::robot() const { return *impl_->robot; }
const KinematicsData& CollisionWorld::kinematics() const { return impl_->kin; }
int CollisionWorld::obstacleCount() const { return static_cast<int>(impl_->obstacles.size()); }

const Obstacle& CollisionWorld::obstacle(int index) const {
  if (index < 0 || index >= obstacleCount()) {
    throw Error("collision world: obstacle index " + std::to_string(index) + " out of range [0, " +
                std::to_string(obstacleCount()) + ")");
  }
  return impl_->obstacles[static_cast<size_t>(index)].description;
}

int CollisionWorld::addObstacle(const Obstacle& obstacle) {
  if (obstacle.attached()) {
    impl_->attach(obstacle);
    return -1;
  }
  ObstacleEntry entry;
  entry.description = obstacle;
  entry.shape = makeShape(obstacle.shape, false,
                          "obstacle '" + obstacle.name + "' (" + shapeKind(obstacle.shape) + ")");
  entry.base_T_shape = toBullet(obstacle.base_T_shape);
  entry.shape_T_base = entry.base_T_shape.inverse();
  entry.shape->shape->getAabb(entry.base_T_shape, entry.aabb_min, entry.aabb_max);
  if (!obstacle.allowed_links.empty()) {
    entry.allowed.assign(impl_->elements.size(), 0);
    for (const std::string& name : obstacle.allowed_links) {
      const int link = impl_->robot->findLink(name);
      if (link < 0) {
        throw Error("obstacle '" + obstacle.name + "': allowed link '" + name +
                    "' is not a link of robot '" + impl_->robot->name() + "'");
      }
      for (size_t i = 0; i < impl_->elements.size(); ++i) {
        if (impl_->elements[i].link == link) entry.allowed[i] = 1;
      }
    }
  }
  impl_->obstacles.push_back(std::move(entry));
  return obstacleCount() - 1;
}

void CollisionWorld::setObstacles(const std::vector<Obstacle>& obstacles) {
  clearObstacles();
  for (const Obstacle& o : obstacles) addObstacle(o);
}

void CollisionWorld::clearObstacles() {
  impl_->obstacles.clear();
  impl_->detachAll();
}

int CollisionWorld::attachedCount() const { return static_cast<int>(impl_->attached.size()); }

bool CollisionWorld::inCollision(const Eigen::VectorXd& q) {
  impl_->update(q);
  return impl_->sceneContact() || impl_->selfContact();
}

bool CollisionWorld::inSceneCollision(const Eigen::VectorXd& q) {
  impl_->update(q);
  return impl_->sceneContact();
}

bool CollisionWorld::inSelfCollision(const Eigen::VectorXd& q) {
  impl_->update(q);
  return impl_->selfContact();
}

bool CollisionWorld::inCollisionAmong(const Eigen::VectorXd& q, const CollisionFocus& focus,
                                      double clearance_m) {
  forwardKinematics(*impl_->robot, impl_->kin, q);
  return focusedQuery(focus, clearance_m);
}

bool CollisionWorld::inCollisionAmong(const KinematicsData& poses, const CollisionFocus& focus,
                                      double clearance_m) {
  if (poses.base_T_link.size() != impl_->kin.base_T_link.size()) {
    throw Error("collision world: poses of " + std::to_string(poses.base_T_link.size()) +
                " links for robot '" + impl_->robot->name() + "' with " +
                std::to_string(impl_->kin.base_T_link.size()));
  }
  impl_->kin = poses;
  return focusedQuery(focus, clearance_m);
}

bool CollisionWorld::focusedQuery(const CollisionFocus& focus, double clearance_m) {
  Impl& w = *impl_;
  if (!w.attached.empty()) {
    throw Error("collision world: a focused query cannot name the " +
                std::to_string(w.attached.size()) + " held bodies; ask inCollision instead");
  }
  const int links = static_cast<int>(w.body_elements.size());
  const int obstacles = obstacleCount();
  auto checkBody = [&](int body) {
    if (body < 0 || body >= links) {
      throw Error("collision world: focus body " + std::to_string(body) + " out of range [0, " +
                  std::to_string(links) + ")");
    }
  };
  for (const auto& [body, o] : focus.scene_pairs) {
    checkBody(body);
    if (o < 0 || o >= obstacles) {
      throw Error("collision world: focus obstacle " + std::to_string(o) + " out of range [0, " +
                  std::to_string(obstacles) + ")");
    }
  }
  for (const auto& [a, b] : focus.self_pairs) {
    checkBody(a);
    checkBody(b);
  }
  ++w.query_stamp;  // no body is posed yet; each is posed when a pair first needs it
  // Every pair below is computed with the arguments the whole-robot queries use (checkBatch's
  // sceneContact or sceneDistance, then selfContact), so each pair's answer is theirs.
  const bool distance = clearance_m > 0;
  for (const auto& [body, o] : focus.scene_pairs) {
    w.poseBody(body);
    const ObstacleEntry& entry = w.obstacles[static_cast<size_t>(o)];
    for (int i : w.body_elements[static_cast<size_t>(body)]) {
      const size_t e = static_cast<size_t>(i);
      const double pad = distance ? clearance_m : 0.0;
      auto exact = [&] { return w.elementObstacle(e, entry, pad, !distance); };
      PairResult r;
      // A mesh obstacle has no support function, and boxes apart need no GJK: `exact` alone.
      // (An allowed pair's `exact` is infinitely far, so it never leaves an axis to try.)
      if (entry.shape->concave ||
          !overlaps(w.element_min[e], w.element_max[e], entry.aabb_min, entry.aabb_max, pad)) {
        r = exact();
      } else if (w.apartByCachedAxis(w.axisSlot(e, static_cast<size_t>(o), true), e, *entry.shape,
                                     entry.base_T_shape, pad, exact, r)) {
        continue;
      }
      if (distance ? r.distance < clearance_m : r.distance <= 0) return true;
    }
  }
  const size_t n = static_cast<size_t>(links);
  for (const auto& [a, b] : focus.self_pairs) {
    if (!w.body_pair_checked[static_cast<size_t>(a) * n + static_cast<size_t>(b)]) continue;
    w.poseBody(a);
    w.poseBody(b);
    for (int i : w.body_elements[static_cast<size_t>(a)]) {
      for (int j : w.body_elements[static_cast<size_t>(b)]) {
        // In the whole robot's order (lower element first), so GJK starts from the same guess.
        const int lo = std::min(i, j), hi = std::max(i, j);
        const size_t l = static_cast<size_t>(lo), h = static_cast<size_t>(hi);
        if (!overlaps(w.element_min[l], w.element_max[l], w.element_min[h], w.element_max[h], 0.0))
          continue;
        PairResult r;
        auto exact = [&] { return w.elementPair(lo, hi, 0.0, false); };
        if (w.apartByCachedAxis(w.axisSlot(l, h, false), l, *w.elements[h].shape, w.element_tf[h],
                                0.0, exact, r))
          continue;
        if (r.distance <= 0) return true;
      }
    }
  }
  return false;
}

int64_t CollisionWorld::pairsSettledByAxis() const { return impl_->axis_settled; }

SignedDistance CollisionWorld::sceneDistance(const Eigen::VectorXd& q, double threshold_m) {
  impl_->update(q);
  SignedDistance out;
  out.distance_m = threshold_m;
  for (size_t i = 0; i < impl_->elements.size(); ++i) {
    for (size_t o = 0; o < impl_->obstacles.size(); ++o) {
      const PairResult r = impl_->elementObstacle(i, impl_->obstacles[o], threshold_m, false);
      if (r.distance < out.distance_m) {
        out.distance_m = r.distance;
        out.beyond_threshold = false;
        out.nearest = impl_->toProximity(i, r);
        out.nearest.obstacle = static_cast<int>(o);
      }
    }
  }
  return out;
}

SignedDistance CollisionWorld::selfDistance(const Eigen::VectorXd& q, double threshold_m) {
  impl_->update(q);
  SignedDistance out;
  out.distance_m = threshold_m;
  for (const auto& [i, j] : impl_->self_pairs) {
    const PairResult r = impl_->elementPair(i, j, threshold_m);
    if (r.distance < out.distance_m) {
      out.distance_m = r.distance;
      out.beyond_threshold = false;
      out.nearest = impl_->toProximity(static_cast<size_t>(i), r);
      out.nearest.other_link = impl_->elements[static_cast<size_t>(j)].body;
    }
  }
  return out;
}

std::vector<Proximity> CollisionWorld::linkProximities(const Eigen::VectorXd& q, double threshold_m,
                                                       bool include_self) {
  impl_->update(q);
  std::vector<Proximity> scene_best(impl_->robot->links().size());
  std::vector<Proximity> self_best(impl_->robot->links().size());
  for (auto& p : scene_best) p.distance_m = threshold_m;
  for (auto& p : self_best) p.distance_m = threshold_m;
  for (size_t i = 0; i < impl_->elements.size(); ++i) {
    for (size_t o = 0; o < impl_->obstacles.size(); ++o) {
      const PairResult r = impl_->elementObstacle(i, impl_->obstacles[o], threshold_m, false);
      Proximity& best = scene_best[static_cast<size_t>(impl_->elements[i].body)];
      if (r.distance < best.distance_m) {
        best = impl_->toProximity(i, r);
        best.obstacle = static_cast<int>(o);
      }
    }
  }
  if (include_self) {
    for (const auto& [i, j] : impl_->self_pairs) {
      const PairResult r = impl_->elementPair(i, j, threshold_m);
      const int body_i = impl_->elements[static_cast<size_t>(i)].body;
      const int body_j = impl_->elements[static_cast<size_t>(j)].body;
      if (r.distance < self_best[static_cast<size_t>(body_i)].distance_m) {
        Proximity p = impl_->toProximity(static_cast<size_t>(i), r);
        p.other_link = body_j;
        self_best[static_cast<size_t>(body_i)] = p;
      }
      if (r.distance < self_best[static_cast<size_t>(body_j)].distance_m) {
        Proximity p = impl_->toProximity(static_cast<size_t>(j), r);
        p.point_on_link_base = toEigen(r.point_b);
        p.point_on_other_base = toEigen(r.point_a);
        p.normal_base = -toEigen(r.normal);
        p.other_link = body_i;
        self_best[static_cast<size_t>(body_j)] = p;
      }
    }
  }
  std::vector<Proximity> out;
  for (size_t l = 0; l < scene_best.size(); ++l) {
    if (scene_best[l].link >= 0) out.push_back(scene_best[l]);
    if (self_best[l].link >= 0) out.push_back(self_best[l]);
  }
  return out;
}

std::vector<Proximity> CollisionWorld::nearPairs(const Eigen::VectorXd& q, double threshold_m,
                                                 bool include_self) {
  impl_->update(q);
  std::map<std::pair<int, int>, Proximity> best;  // (body, obstacle or -1 - other body)
  for (size_t i = 0; i < impl_->elements.size(); ++i) {
    for (size_t o = 0; o < impl_->obstacles.size(); ++o) {
      const PairResult r = impl_->elementObstacle(i, impl_->obstacles[o], threshold_m, false);
      if (!(r.distance < threshold_m)) continue;
      const std::pair<int, int> key{impl_->elements[i].body, static_cast<int>(o)};
      auto it = best.find(key);
      if (it != best.end() && it->second.distance_m <= r.distance) continue;
      Proximity p = impl_->toProximity(i, r);
      p.obstacle = static_cast<int>(o);
      best[key] = p;
    }
  }
  if (include_self) {
    for (const auto& [i, j] : impl_->self_pairs) {
      const PairResult r = impl_->elementPair(i, j, threshold_m);
      if (!(r.distance < threshold_m)) continue;
      int a = i, b = j;
      PairResult rr = r;
      if (impl_->elements[static_cast<size_t>(a)].body >
          impl_->elements[static_cast<size_t>(b)].body) {
        std::swap(a, b);
        std::swap(rr.point_a, rr.point_b);
        rr.normal = -rr.normal;
      }
      const int body_a = impl_->elements[static_cast<size_t>(a)].body,
                body_b = impl_->elements[static_cast<size_t>(b)].body;
      const std::pair<int, int> key{body_a, -1 - body_b};
      auto it = best.find(key);
      if (it != best.end() && it->second.distance_m <= rr.distance) continue;
      Proximity p = impl_->toProximity(static_cast<size_t>(a), rr);
      p.other_link = body_b;
      best[key] = p;
    }
  }
  std::vector<Proximity> out;
  out.reserve(best.size());
  for (auto& [key, p] : best) out.push_back(p);
  return out;
}

std::vector<std::pair<int, int>> CollisionWorld::selfCollidingPairs(const Eigen::VectorXd& q,
                                                                    bool include_disabled) {
  impl_->update(q);
  std::vector<std::pair<int, int>> out;
  const auto& pairs = include_disabled ? impl_->nonadjacent_pairs : impl_->self_pairs;
  for (const auto& [i, j] : pairs) {
    std::pair<int, int> bodies{impl_->elements[static_cast<size_t>(i)].body,
                               impl_->elements[static_cast<size_t>(j)].body};
    if (bodies.first > bodies.second) std::swap(bodies.first, bodies.second);
    if (std::find(out.begin(), out.end(), bodies) != out.end()) continue;
    if (impl_->elementPair(i, j, 0.0, false).distance <= 0) out.push_back(bodies);
  }
  return out;
}

bool CollisionWorld::segmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                 double resolution_rad) {
  const int n = segmentSteps(a, b, resolution_rad);
  for (int i : coarseToFineOrder(n)) {
    if (inCollision(segmentPoint(a, b, i, n))) return false;
  }
  return true;
}

BatchResult CollisionWorld::checkBatch(const std::vector<Eigen::VectorXd>& configurations,
                                       const BatchOptions& options) {
  BatchResult result;
  result.flagged.reserve(configurations.size());
  for (size_t k = 0; k < configurations.size(); ++k) {
    bool flag;
    if (options.clearance_m > 0) {
      flag = sceneDistance(configurations[k], options.clearance_m).distance_m < options.clearance_m;
    } else {
      impl_->update(configurations[k]);
      flag = impl_->sceneContact();
    }
    if (!flag && options.include_self) flag = impl_->selfContact();
    result.flagged.push_back(flag ? 1 : 0);
    ++result.checked;
    if (flag) {
      ++result.flagged_count;
      if (result.first_flagged < 0) result.first_flagged = static_cast<int>(k);
      if (options.stop_at_first) break;
    }
  }
  return result;
}

}  // namespace fmp
