// Parametric object kinds (tables, shelves, bins, cubbies, cabinets, drawers, ...) as primitives.
#include "fmp/generator/objects.h"

#include <cmath>
#include <limits>

#include "fmp/core/error.h"

namespace fmp::generator {
namespace {

constexpr double kRequired = std::numeric_limits<double>::quiet_NaN();

Eigen::Isometry3d at(double x, double y, double z, double yaw = 0.0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

}  // namespace

/// Accumulates parts and surfaces of one object, from its kind's sampled parameters.
class KindBuilder {
 public:
  KindBuilder(const KindInfo& kind, const ObjectParams& params, std::string where)
      : kind_(kind), params_(params), where_(std::move(where)) {}

  /// A parameter's value; a missing one is an error naming it.
  double p(const char* name) const {
    auto it = params_.find(name);
    if (it == params_.end() || std::isnan(it->second))
      throw Error(where_ + "/params/" + name + ": required for a " + kind_.name);
    return it->second;
  }
  /// p(name) rounded to an integer.
  int count(const char* name) const { return static_cast<int>(std::lround(p(name))); }
  bool has(const std::string& name) const { return params_.count(name) > 0; }
  double value(const std::string& name) const { return params_.at(name); }
  const std::string& where() const { return where_; }

  void box(const std::string& name, double sx, double sy, double sz,
           const Eigen::Isometry3d& pose) {
    if (!(sx > 0 && sy > 0 && sz > 0)) {
      throw Error(where_ + ": part '" + name + "' has a non-positive size (" + std::to_string(sx) +
                  " x " + std::to_string(sy) + " x " + std::to_string(sz) +
                  " m); the parameters do not fit together");
    }
    geometry_.parts.push_back({name, Box{Eigen::Vector3d(sx, sy, sz)}, pose});
  }
  void part(const std::string& name, const Shape& shape, const Eigen::Isometry3d& pose) {
    geometry_.parts.push_back({name, shape, pose});
  }
  void surface(const std::string& name, double x, double y, double z, double sx, double sy,
               double headroom = 1e9, double yaw = 0.0) {
    if (sx <= 0 || sy <= 0) return;
    geometry_.surfaces.push_back({name, at(x, y, z, yaw), Eigen::Vector2d(sx, sy), headroom});
  }
  void meshSolid(double sx, double sy, double sz, const Eigen::Isometry3d& pose) {
    geometry_.mesh_solids.push_back({"solid", Box{Eigen::Vector3d(sx, sy, sz)}, pose});
  }
  void cavity(double sx, double sy, double sz, const Eigen::Isometry3d& pose) {
    geometry_.cavities.push_back({Box{Eigen::Vector3d(sx, sy, sz)}, pose});
  }
  ObjectGeometry finish();

 private:
  const KindInfo& kind_;
  const ObjectParams& params_;
  std::string where_;
  ObjectGeometry geometry_;
};

ObjectGeometry KindBuilder::finish() {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const Obstacle& p : geometry_.parts) {
    Eigen::Vector3d half;
    if (const auto* b = std::get_if<Box>(&p.shape)) {
      half = b->size_m / 2;
    } else if (const auto* c = std::get_if<Cylinder>(&p.shape))
      half = Eigen::Vector3d(c->radius_m, c->radius_m, c->length_m / 2);
    else if (const auto* s = std::get_if<Sphere>(&p.shape))
      half = Eigen::Vector3d::Constant(s->radius_m);
    else if (const auto* c = std::get_if<Capsule>(&p.shape))
      half = Eigen::Vector3d(c->radius_m, c->radius_m, c->length_m / 2 + c->radius_m);
    else
      half = Eigen::Vector3d::Zero();
    const Eigen::Vector3d extent = p.base_T_shape.linear().cwiseAbs() * half;
    lo = lo.cwiseMin(p.base_T_shape.translation() - extent);
    hi = hi.cwiseMax(p.base_T_shape.translation() + extent);
  }
  geometry_.min_corner = lo;
  geometry_.max_corner = hi;
  return geometry_;
}

namespace {

/// An open box (floor + four walls) of outer size d x w x h, its floor at z0, centred at (cx, 0).
void openBox(KindBuilder& b, const std::string& prefix, double cx, double z0, double d, double w,
             double h, double t, bool surface_floor) {
  b.box(prefix + "floor", d, w, t, at(cx, 0, z0 + t / 2));
  b.box(prefix + "front", t, w, h, at(cx - d / 2 + t / 2, 0, z0 + h / 2));
  b.box(prefix + "back", t, w, h, at(cx + d / 2 - t / 2, 0, z0 + h / 2));
  b.box(prefix + "left", d - 2 * t, t, h, at(cx, w / 2 - t / 2, z0 + h / 2));
  b.box(prefix + "right", d - 2 * t, t, h, at(cx, -w / 2 + t / 2, z0 + h / 2));
  if (surface_floor) b.surface("floor", cx, 0, z0 + t, d - 2 * t, w - 2 * t, h - t);
}

/// Carcass (bottom, top, sides, back) of outer size d x w x h, open at the front (−x).
void carcass(KindBuilder& b, double d, double w, double h, double t) {
  b.box("bottom", d, w, t, at(0, 0, t / 2));
  b.box("top", d, w, t, at(0, 0, h - t / 2));
  b.box("side_left", d, t, h - 2 * t, at(0, w / 2 - t / 2, h / 2));
  b.box("side_right", d, t, h - 2 * t, at(0, -w / 2 + t / 2, h / 2));
  b.box("back", t, w - 2 * t, h - 2 * t, at(d / 2 - t / 2, 0, h / 2));
  b.surface("top", 0, 0, h, d, w);
}

void buildBox(KindBuilder& b) {
  const double sz = b.p("size_z");
  b.box("box", b.p("size_x"), b.p("size_y"), sz, at(0, 0, sz / 2));
  b.surface("top", 0, 0, sz, b.p("size_x"), b.p("size_y"));
}

void buildCylinder(KindBuilder& b) {
  const double r = b.p("radius"), h = b.p("height");
  b.part("cylinder", Cylinder{r, h}, at(0, 0, h / 2));
  b.surface("top", 0, 0, h, r * std::sqrt(2.0), r * std::sqrt(2.0));
}

void buildSphere(KindBuilder& b) {
  const double r = b.p("radius");
  b.part("sphere", Sphere{r}, at(0, 0, r));
}

void buildCapsule(KindBuilder& b) {
  const double r = b.p("radius"), l = b.p("length");
  b.part("capsule", Capsule{r, l}, at(0, 0, r + l / 2));
}

void buildTable(KindBuilder& b) {
  const double w = b.p("width"), d = b.p("depth"), h = b.p("height"), t = b.p("top_thickness"),
               lw = b.p("leg_width");
  b.box("top", d, w, t, at(0, 0, h - t / 2));
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      b.box("leg", lw, lw, h - t, at(sx * (d / 2 - lw / 2), sy * (w / 2 - lw / 2), (h - t) / 2));
    }
  }
  b.surface("top", 0, 0, h, d, w);
}

void buildShelf(KindBuilder& b) {
  const double w = b.p("width"), d = b.p("depth"), h = b.p("height"), t = b.p("board_thickness");
  const int levels = b.count("levels");
  const int dividers = b.count("dividers");
  const bool back = b.p("back") > 0.5, sides = b.p("sides") > 0.5;
  if (levels < 1) throw Error(b.where() + "/params/levels: must be >= 1");
  const double spacing = (h - t) / levels;
  const double inner_w = w - (sides ? 2 * t : 0);
  const double inner_d = d - (back ? t : 0);
  const double cx = back ? -t / 2 : 0.0;
  for (int k = 0; k <= levels; ++k) b.box("board", d, inner_w, t, at(0, 0, k * spacing + t / 2));
  if (sides) {
    b.box("side", d, t, h, at(0, w / 2 - t / 2, h / 2));
    b.box("side", d, t, h, at(0, -w / 2 + t / 2, h / 2));
  }
  if (back) b.box("back", t, inner_w, h, at(d / 2 - t / 2, 0, h / 2));
  const double cell_w = (inner_w - dividers * t) / (dividers + 1);
  for (int k = 0; k < levels; ++k) {
    const double z = k * spacing + t;
    for (int c = 0; c < dividers; ++c) {
      const double y = -inner_w / 2 + (c + 1) * cell_w + c * t + t / 2;
      b.box("divider", inner_d, t, spacing - t, at(cx, y, z + (spacing - t) / 2));
    }
    for (int c = 0; c <= dividers; ++c) {
      const double y = -inner_w / 2 + c * (cell_w + t) + cell_w / 2;
      b.surface("level:" + std::to_string(k), cx, y, z, inner_d, cell_w, spacing - t);
    }
  }
  b.surface("top", 0, 0, h, d, w);
}

void buildBin(KindBuilder& b) {
  const double w = b.p("width"), d = b.p("depth"), h = b.p("height"), t = b.p("wall_thickness");
  if (2 * t >= std::min(w, d) || t >= h)
    throw Error(b.where() + "/params/wall_thickness: " + std::to_string(t) + " m does not fit a " +
                std::to_string(d) + " x " + std::to_string(w) + " x " + std::to_string(h) +
                " m bin");
  openBox(b, "", 0, 0, d, w, h, t, true);
  // Mesh: the outer block minus the cavity (CGAL corefinement difference); a lid adds a slab.
  b.meshSolid(d, w, h, at(0, 0, h / 2));
  b.cavity(d - 2 * t, w - 2 * t, h, at(0, 0, t + h / 2));
  if (b.p("lid") > 0.5) {
    b.box("lid", d, w, t, at(0, 0, h + t / 2));
    b.surface("top", 0, 0, h + t, d, w);
  }
}

void buildCubby(KindBuilder& b) {
  const int rows = b.count("rows"), cols = b.count("cols");
  const double cw = b.p("cell_width"), ch = b.p("cell_height"), d = b.p("depth"),
               t = b.p("thickness");
  if (rows < 1 || cols < 1) throw Error(b.where() + "/params: rows and cols must be >= 1");
  const double w = cols * cw + (cols + 1) * t, h = rows * ch + (rows + 1) * t;
  for (int r = 0; r <= rows; ++r) b.box("board", d, w, t, at(0, 0, r * (ch + t) + t / 2));
  for (int c = 0; c <= cols; ++c)
    b.box("upright", d, t, h - 2 * t, at(0, -w / 2 + t / 2 + c * (cw + t), h / 2));
  b.box("back", t, w, h, at(d / 2 + t / 2, 0, h / 2));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      b.surface("level:" + std::to_string(r), 0, -w / 2 + t + cw / 2 + c * (cw + t),
                r * (ch + t) + t, d, cw, ch);
    }
  }
  b.surface("top", 0, 0, h, d, w);
}

void buildCabinet(KindBuilder& b) {
  const double w = b.p("width"), d = b.p("depth"), h = b.p("height"), t = b.p("thickness");
  const int levels = b.count("levels");
  if (levels < 1) throw Error(b.where() + "/params/levels: must be >= 1");
  carcass(b, d, w, h, t);
  const double spacing = (h - 2 * t - (levels - 1) * t) / levels;
  for (int k = 0; k < levels; ++k) {
    const double z = t + k * (spacing + t);
    if (k > 0) b.box("shelf", d - t, w - 2 * t, t, at(-t / 2, 0, z - t / 2));
    b.surface("level:" + std::to_string(k), -t / 2, 0, z, d - t, w - 2 * t, spacing);
  }
  const double angle = b.p("door_angle_deg") * M_PI / 180.0;
  const double side = b.p("door_side") > 0.5 ? -1.0 : 1.0;  // hinge at +y (0) or -y (1)
  // Closed, the door spans the front; it swings outwards (towards -x) about its hinge.
  const Eigen::Vector2d hinge(-d / 2, side * w / 2);
  const double yaw = -side * angle;
  const Eigen::Vector2d centre =
      hinge + Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(-t / 2, -side * w / 2);
  b.box("door", t, w, h, at(centre.x(), centre.y(), h / 2, yaw));
}

void buildDrawers(KindBuilder& b) {
  const double w = b.p("width"), d = b.p("depth"), h = b.p("height"), t = b.p("thickness");
  const int rows = b.has("rows") ? b.count("rows") : 1;  // a drawer is a dresser of one row
  if (rows < 1) throw Error(b.where() + "/params/rows: must be >= 1");
  carcass(b, d, w, h, t);
  const double slot = (h - 2 * t - (rows - 1) * t) / rows;
  const double gap = 0.005;
  for (int r = 0; r < rows; ++r) {
    const double z0 = t + r * (slot + t);
    if (r > 0) b.box("separator", d - t, w - 2 * t, t, at(-t / 2, 0, z0 - t / 2));
    const std::string own = "pull_out_" + std::to_string(r);  // KindInfo::per_row_param
    const double pull = b.has(own) ? b.value(own) : b.p("pull_out");
    const double dd = d - t - gap, dw = w - 2 * t - 2 * gap, dh = slot - gap;
    const double cx = -t / 2 - gap / 2 - pull;
    openBox(b, "drawer_" + std::to_string(r) + "_", cx, z0, dd, dw, dh, t, false);
    // Reachable only when pulled out far enough to put a tool in.
    if (pull > 0.08)
      b.surface("floor", cx - dd / 2 + std::min(pull, dd) / 2 + t / 2, 0, z0 + t,
                std::min(pull, dd) - t, dw - 2 * t, dh - t);
  }
}

void buildWall(KindBuilder& b) {
  const double w = b.p("width"), h = b.p("height"), t = b.p("thickness");
  b.box("wall", t, w, h, at(0, 0, h / 2));
  b.surface("top", 0, 0, h, t, w);
}

}  // namespace

const std::vector<KindInfo>& kindTable() {
  // Surfaces: scenes/README.md, "Surfaces an object offers".
  static const std::vector<KindInfo> kKinds = {
      {"box",
       {{"size_x", kRequired}, {"size_y", kRequired}, {"size_z", kRequired}},
       {"top"},
       "",
       "",
       "",
       buildBox},
      {"cylinder", {{"radius", kRequired}, {"height", kRequired}}, {}, "", "", "", buildCylinder},
      {"sphere", {{"radius", kRequired}}, {}, "", "", "", buildSphere},
      {"capsule", {{"radius", kRequired}, {"length", kRequired}}, {}, "", "", "", buildCapsule},
      {"table",
       {{"width", kRequired},
        {"depth", kRequired},
        {"height", kRequired},
        {"top_thickness", 0.04},
        {"leg_width", 0.05}},
       {"top"},
       "",
       "",
       "",
       buildTable},
      {"shelf",
       {{"width", kRequired},
        {"depth", kRequired},
        {"height", kRequired},
        {"levels", 3},
        {"board_thickness", 0.02},
        {"dividers", 0},
        {"back", 1},
        {"sides", 1}},
       {"top", "level"},
       "",
       "levels",
       "",
       buildShelf},
      {"bin",
       {{"width", kRequired},
        {"depth", kRequired},
        {"height", kRequired},
        {"wall_thickness", 0.01},
        {"lid", 0}},
       {"top", "floor"},
       "lid",
       "",
       "",
       buildBin},
      {"cubby",
       {{"rows", kRequired},
        {"cols", kRequired},
        {"cell_width", kRequired},
        {"cell_height", kRequired},
        {"depth", kRequired},
        {"thickness", 0.015}},
       {"top", "level"},
       "",
       "rows",
       "",
       buildCubby},
      {"cabinet",
       {{"width", kRequired},
        {"depth", kRequired},
        {"height", kRequired},
        {"thickness", 0.02},
        {"levels", 2},
        {"door_angle_deg", 90},
        {"door_side", 0}},
       {"top", "level"},
       "",
       "levels",
       "",
       buildCabinet},
      {"drawer",
       {{"width", kRequired},
        {"depth", kRequired},
        {"height", kRequired},
        {"thickness", 0.015},
        {"pull_out", 0.2}},
       {"top", "floor"},
       "",
       "",
       "",
       buildDrawers},
      {"dresser",
       {{"width", kRequired},
        {"depth", kRequired},
        {"height", kRequired},
        {"rows", 3},
        {"thickness", 0.015},
        {"pull_out", 0.2}},
       {"top", "floor"},
       "",
       "",
       "pull_out",
       buildDrawers},
      {"wall",
       {{"width", kRequired}, {"height", kRequired}, {"thickness", 0.05}},
       {"top"},
       "",
       "",
       "",
       buildWall},
  };
  return kKinds;
}

const KindInfo* findKind(const std::string& name) {
  for (const KindInfo& k : kindTable())
    if (k.name == name) return &k;
  return nullptr;
}

ObjectGeometry buildObject(const std::string& kind, const ObjectParams& params,
                           const std::string& where) {
  const KindInfo* info = findKind(kind);
  if (!info) throw Error(where + ": unknown object kind '" + kind + "'");
  KindBuilder b(*info, params, where);
  info->build(b);
  return b.finish();
}

}  // namespace fmp::generator
