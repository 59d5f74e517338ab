// Scene assembly with Bullet-checked placement, IK goal sampling and resumable shard jobs.
#include "fmp/generator/generate.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/ik.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/core/settings_fields.h"
#include "fmp/core/shutdown.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/core/tessellate.h"
#include "fmp/db/provenance.h"
#include "fmp/generator/objects.h"

namespace fmp::generator {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Isometry3d poseXyzYaw(double x, double y, double z, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

struct PlacedObject {
  std::string id;    ///< spec id (copies share it)
  std::string name;  ///< id_k
  std::string kind;
  ObjectGeometry geometry;
  Eigen::Isometry3d world_T_object;
  std::map<std::string, double> params;
  std::vector<Obstacle> world_parts;
};

std::vector<Obstacle> worldParts(const ObjectGeometry& g, const Eigen::Isometry3d& world_T_object,
                                 const std::string& name) {
  std::vector<Obstacle> out;
  for (const Obstacle& p : g.parts)
    out.push_back({name + "/" + p.name, p.shape, world_T_object * p.base_T_shape});
  return out;
}

/// True when a surface called `surface` answers a spec's `wanted` ("level" means any level:K).
bool surfaceMatches(const std::string& surface, const std::string& wanted) {
  return surface == wanted || (wanted == "level" && surface.rfind("level:", 0) == 0);
}

const Surface* pickSurface(const PlacedObject& object, const std::string& name, Rng& rng) {
  std::vector<const Surface*> matches;
  for (const Surface& s : object.geometry.surfaces) {
    if (surfaceMatches(s.name, name)) matches.push_back(&s);
  }
  if (matches.empty()) return nullptr;
  return matches[static_cast<size_t>(rng() % matches.size())];
}

std::map<std::string, double> sampleParams(const ObjectSpec& o, Rng& rng,
                                           const std::string& where) {
  const KindInfo* kind = findKind(o.kind);
  if (!kind) throw Error(where + "/kind: unknown object kind '" + o.kind + "'");
  ObjectParams params = kind->params;
  for (const auto& [k, d] : o.params) {
    if (!params.count(k))
      throw Error(where + "/params/" + k + ": unknown parameter of a " + o.kind);
    params[k] = d.sample(rng);
  }
  // A per-row parameter (the dresser's pull_out) is drawn again for each row.
  if (const std::string& each = kind->per_row_param; !each.empty()) {
    const int rows = static_cast<int>(std::lround(params["rows"]));
    const auto given = o.params.find(each);
    for (int r = 0; r < rows; ++r) {
      params[each + "_" + std::to_string(r)] =
          given != o.params.end() ? given->second.sample(rng) : params[each];
    }
  }
  return params;
}

}  // namespace

Eigen::Isometry3d targetPose(const TargetRegion& region, const Eigen::Vector3d& point_base,
                             Rng& rng) {
  const TargetSpec& spec = *region.spec;
  Eigen::Matrix3d r;
  if (spec.orientation == "horizontal_in") {
    Eigen::Vector3d z = region.into_base;
    z.z() = 0;
    z.normalize();
    const Eigen::Vector3d x0 = Eigen::Vector3d::UnitZ().cross(z).normalized();
    const double roll = (uniform01(rng) * 2 - 1) * M_PI;
    r.col(2) = z;
    r.col(0) = Eigen::AngleAxisd(roll, z) * x0;
    r.col(1) = z.cross(r.col(0));
  } else {
    const double yaw = (uniform01(rng) * 2 - 1) * M_PI;
    r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
  }
  double tilt = spec.tilt_deg.sample(rng) * kDeg;
  if (spec.orientation == "free" && tilt == 0.0) tilt = M_PI;  // any orientation
  if (tilt != 0.0) {
    const double azimuth = uniform01(rng) * 2 * M_PI;
    const Eigen::Vector3d axis = r * Eigen::Vector3d(std::cos(azimuth), std::sin(azimuth), 0);
    r = Eigen::AngleAxisd(uniform01(rng) * tilt, axis) * r;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r;
  pose.translation() = point_base;
  return pose;
}

AssembledScene assembleScene(const Spec& spec, uint64_t seed, const SceneSettings& settings) {
  Rng rng(seed);
  AssembledScene out;
  Rejections& rejections = out.rejections;
  const double ground = spec.ground_z.sample(rng);
  const Eigen::Isometry3d world_T_base =
      poseXyzYaw(spec.base_x.sample(rng), spec.base_y.sample(rng), spec.base_z.sample(rng),
                 spec.base_yaw_deg.sample(rng) * kDeg);
  const Eigen::Vector3d base_axis = world_T_base.translation();
  const Obstacle keep_out{"robot_base_volume", Cylinder{settings.base_clearance_m, 4.0},
                          poseXyzYaw(base_axis.x(), base_axis.y(), base_axis.z(), 0.0)};
  std::vector<PlacedObject> placed;
  nlohmann::json objects_meta = nlohmann::json::array();

  for (size_t oi = 0; oi < spec.objects.size(); ++oi) {
    const ObjectSpec& o = spec.objects[oi];
    const std::string where = spec.path + ": /objects/" + std::to_string(oi);
    const int copies = std::max(0, o.count.sampleInt(rng));
    for (int copy = 0; copy < copies; ++copy) {
      const std::string name = copies > 1 || o.count.kind() != Distribution::Kind::Constant
                                   ? o.id + "_" + std::to_string(copy)
                                   : o.id;
      bool done = false;
      for (int attempt = 0; attempt < settings.placement_tries && !done; ++attempt) {
        PlacedObject obj;
        obj.id = o.id;
        obj.name = name;
        obj.kind = o.kind;
        obj.params = sampleParams(o, rng, where);
        obj.geometry = buildObject(o.kind, obj.params, where);
        const PlacementSpec& pl = o.place;
        const std::string& rel = pl.relation;
        std::vector<const PlacedObject*> ignore;
        double lift = 0.0;
        if (rel == "from_base" || rel == "within_reach") {
          const double dist =
              rel == "from_base"
                  ? pl.distance.sample(rng)
                  : pl.min_distance.sample(rng) + uniform01(rng) * (pl.max_distance.sample(rng) -
                                                                    pl.min_distance.sample(rng));
          const double bearing = pl.bearing_deg.sample(rng) * kDeg;
          const double z = pl.has_z ? pl.z.sample(rng) : ground;
          obj.world_T_object = poseXyzYaw(dist * std::cos(bearing), dist * std::sin(bearing), z,
                                          bearing + pl.yaw_deg.sample(rng) * kDeg);
        } else if (rel == "on" || rel == "inside") {
          const PlacedObject* support = nullptr;
          std::vector<const PlacedObject*> candidates;
          for (const PlacedObject& p : placed)
            if (p.id == pl.other) candidates.push_back(&p);
          if (candidates.empty())
            throw Error(where + "/place: no placed object with id '" + pl.other + "'");
          support = candidates[static_cast<size_t>(rng() % candidates.size())];
          const Surface* surface = pickSurface(*support, pl.surface, rng);
          if (surface == nullptr) {
            throw Error(where + "/place/surface: a " + support->kind + " has no surface '" +
                        pl.surface + "'");
          }
          const double margin = pl.margin.sample(rng);
          const double yaw = pl.yaw_deg.sample(rng) * kDeg;
          // The object's footprint at this yaw (relative to the support) must fit the surface.
          const Eigen::Vector3d& lo = obj.geometry.min_corner;
          const Eigen::Vector3d& hi = obj.geometry.max_corner;
          const double ex = std::max(-lo.x(), hi.x()), ey = std::max(-lo.y(), hi.y());
          const double c = std::abs(std::cos(yaw)), sn = std::abs(std::sin(yaw));
          const double free_x = surface->size_m.x() / 2 - margin - (c * ex + sn * ey);
          const double free_y = surface->size_m.y() / 2 - margin - (sn * ex + c * ey);
          if (free_x < 0 || free_y < 0) {
            ++rejections["placement:" + o.id + ":too_large_for_surface"];
            continue;
          }
          if (hi.z() > surface->headroom_m) {
            ++rejections["placement:" + o.id + ":too_tall_for_surface"];
            continue;
          }
          const double x = (uniform01(rng) * 2 - 1) * free_x, y = (uniform01(rng) * 2 - 1) * free_y;
          obj.world_T_object =
              support->world_T_object * surface->object_T_surface * poseXyzYaw(x, y, 0, yaw);
          ignore.push_back(support);
          lift = 5e-4;  // resting contact is not interpenetration
        } else if (rel == "against_wall") {
          const PlacedObject* wall = nullptr;
          for (const PlacedObject& p : placed)
            if (p.id == pl.other) wall = &p;
          if (wall == nullptr)
            throw Error(where + "/place/wall: no placed object with id '" + pl.other + "'");
          const double depth_back = obj.geometry.max_corner.x();
          const double wall_front = wall->geometry.min_corner.x();
          const double z = pl.has_z ? pl.z.sample(rng) : ground;
          Eigen::Isometry3d pose =
              wall->world_T_object * poseXyzYaw(wall_front - pl.gap.sample(rng) - depth_back - 1e-3,
                                                pl.offset.sample(rng), 0, 0);
          pose.translation().z() = z;
          obj.world_T_object = pose;
          ignore.push_back(wall);
        } else {
          throw Error(where + "/place/relation: unknown relation '" + rel + "'");
        }
        obj.world_T_object.translation().z() += lift;
        obj.world_parts = worldParts(obj.geometry, obj.world_T_object, obj.name);
        // Bullet checks: no interpenetration with placed objects (except the support or
        // container), and the robot base volume stays clear.
        bool clash = false;
        for (const Obstacle& part : obj.world_parts) {
          if (obstacleDistance(part, keep_out) <= 0) {
            ++rejections["placement:" + o.id + ":robot_base_volume"];
            clash = true;
            break;
          }
          for (const PlacedObject& other : placed) {
            if (std::find(ignore.begin(), ignore.end(), &other) != ignore.end()) continue;
            for (const Obstacle& q : other.world_parts) {
              if (obstacleDistance(part, q) <= 0) {
                ++rejections["placement:" + o.id + ":collides_with:" + other.id];
                clash = true;
                break;
              }
            }
            if (clash) break;
          }
          if (clash) break;
        }
        if (clash) continue;
        placed.push_back(std::move(obj));
        done = true;
      }
      if (!done) {
        std::string counts;
        for (const auto& [reason, n] : rejections) {
          if (reason.rfind("placement:" + o.id + ":", 0) == 0)
            counts += (counts.empty() ? "" : ", ") + reason.substr(11 + o.id.size()) + " " +
                      std::to_string(n);
        }
        throw PlacementError(where + ": object '" + o.id + "' could not be placed in " +
                             std::to_string(settings.placement_tries) +
                             " tries (rejections: " + (counts.empty() ? "none" : counts) + ")");
      }
    }
  }

  // Everything into the robot base frame.
  const Eigen::Isometry3d base_T_world = world_T_base.inverse();
  Scene& scene = out.scene;
  scene.family = spec.name;
  scene.world_T_base = world_T_base;
  int unions = 0, concatenated = 0;
  for (const PlacedObject& obj : placed) {
    for (const Obstacle& part : obj.world_parts)
      scene.obstacles.push_back({part.name, part.shape, base_T_world * part.base_T_shape});
    std::string how;
    const TriangleMesh mesh = objectMesh(obj.geometry, &how);
    if (static_cast<int>(mesh.faces.size()) > settings.max_triangles_per_object) {
      throw Error(spec.path + ": object '" + obj.name + "' (" + obj.kind + ") has " +
                  std::to_string(mesh.faces.size()) + " triangles, more than the " +
                  std::to_string(settings.max_triangles_per_object) + " allowed per object");
    }
    (how == "concatenated" ? concatenated : unions) += 1;
    appendTransformed(scene.mesh, mesh, base_T_world * obj.world_T_object);
    nlohmann::json meta{{"id", obj.id},
                        {"name", obj.name},
                        {"kind", obj.kind},
                        {"pose", poseToJson(base_T_world * obj.world_T_object)},
                        {"parts", obj.geometry.parts.size()},
                        {"triangles", mesh.faces.size()},
                        {"mesh", how}};
    for (const auto& [k, v] : obj.params) meta["params"][k] = v;
    objects_meta.push_back(meta);
  }
  // Target regions.
  nlohmann::json targets_meta = nlohmann::json::array();
  for (const TargetSpec& t : spec.targets) {
    for (const PlacedObject& obj : placed) {
      if (obj.id != t.object) continue;
      for (const Surface& s : obj.geometry.surfaces) {
        if (!surfaceMatches(s.name, t.surface)) continue;
        TargetRegion region;
        region.id = t.id;
        region.spec = &t;
        region.base_T_surface = base_T_world * obj.world_T_object * s.object_T_surface;
        region.size_m = s.size_m;
        region.headroom_m = s.headroom_m;
        region.into_base = (base_T_world * obj.world_T_object).linear().col(0);
        out.targets.push_back(region);
        targets_meta.push_back({{"id", t.id},
                                {"object", obj.name},
                                {"surface", s.name},
                                {"pose", poseToJson(region.base_T_surface)},
                                {"size", {s.size_m.x(), s.size_m.y()}},
                                {"headroom", std::min(s.headroom_m, 10.0)}});
      }
    }
  }
  if (out.targets.empty())
    throw Error(spec.path +
                ": no target region exists in the scene (check /targets object and surface names)");
  // Point cloud.
  if (settings.cloud == "camera") {
    scene.points =
        renderDepthPoints(scene.mesh, settings.camera, settings.points, mixSeed(seed ^ 0xC0FFEE));
  } else if (settings.cloud == "surface") {
    scene.points = sampleSurface(scene.mesh, settings.points, mixSeed(seed ^ 0xC0FFEE));
  } else {
    throw Error("point cloud mode '" + settings.cloud + "': expected surface or camera");
  }
  scene.metadata = {{"objects", objects_meta},
                    {"targets", targets_meta},
                    {"ground_z", ground},
                    {"mesh_unions", unions},
                    {"mesh_concatenated", concatenated},
                    {"triangles", scene.mesh.faces.size()},
                    {"primitives", scene.obstacles.size()},
                    {"point_cloud", settings.cloud}};
  return out;
}

namespace {

/// "" when q is free with clearance (scene) and has no self collision; otherwise why not
/// ("self" or "scene:<link>").
std::string collisionReason(CollisionWorld& world, CollisionChecker* screen,
                            const Eigen::VectorXd& q, double clearance) {
  if (screen != nullptr) {
    BatchOptions free_with_clearance;
    free_with_clearance.clearance_m = std::max(clearance, 1e-6);
    if (screen->checkBatch({q}, free_with_clearance).flagged_count == 0)
      return "";  // conservative: Bullet agrees
  }
  if (world.inSelfCollision(q)) return "self";
  const SignedDistance d = world.sceneDistance(q, std::max(clearance, 1e-6));
  if (d.distance_m >= clearance) return "";
  return "scene:" + world.robot().links()[static_cast<size_t>(d.nearest.link)].name;
}

bool configurationFree(CollisionWorld& world, CollisionChecker* screen, const Eigen::VectorXd& q,
                       double clearance) {
  return collisionReason(world, screen, q, clearance).empty();
}

struct Goal {
  Eigen::VectorXd q;
  Eigen::Isometry3d pose;
  std::string target;
};

/// One goal in a weighted-random target region, or none (reason counted); IK starts from
/// `neutral`.
std::optional<Goal> sampleGoal(const Spec& spec, const AssembledScene& scene,
                               const RobotModel& robot, const Eigen::VectorXd& neutral,
                               CollisionWorld& world, CollisionChecker* screen, Rng& rng,
                               Rejections& rejections, const std::string& exclude) {
  std::vector<const TargetRegion*> regions;
  double total = 0;
  for (const TargetRegion& r : scene.targets) {
    if (r.id == exclude && scene.targets.size() > 1) continue;
    regions.push_back(&r);
    total += r.spec->weight;
  }
  if (regions.empty() || !(total > 0)) return std::nullopt;
  double pick = uniform01(rng) * total;
  const TargetRegion* region = regions.back();
  for (const TargetRegion* r : regions) {
    if ((pick -= r->spec->weight) < 0) {
      region = r;
      break;
    }
  }
  const double margin = region->spec->margin.sample(rng);
  const double height = std::min(region->spec->height.sample(rng), region->headroom_m - 0.03);
  const double hx = region->size_m.x() / 2 - margin, hy = region->size_m.y() / 2 - margin;
  if (hx < 0 || hy < 0 || height < 0) {
    ++rejections["goal:" + region->id + ":region_too_small"];
    return std::nullopt;
  }
  const Eigen::Vector3d point =
      region->base_T_surface *
      Eigen::Vector3d((uniform01(rng) * 2 - 1) * hx, (uniform01(rng) * 2 - 1) * hy, height);
  const Eigen::Isometry3d pose = targetPose(*region, point, rng);
  IkSettings ik;
  ik.restarts = spec.problems.ik_attempts;
  const IkResult result = solveIk(robot, pose, neutral, rng, ik);
  if (result.status != IkStatus::Solved) {
    ++rejections["goal:" + region->id + ":ik_failed"];
    return std::nullopt;
  }
  if (const std::string why = collisionReason(world, screen, result.q, spec.problems.clearance_m);
      !why.empty()) {
    ++rejections["goal:" + region->id + ":in_collision:" + why];
    return std::nullopt;
  }
  return Goal{result.q, pose, region->id};
}

}  // namespace

Eigen::VectorXd neutralStart(const Spec& spec, const RobotModel& robot) {
  const std::vector<double>& given = spec.problems.neutral_q;
  if (!given.empty() && static_cast<int>(given.size()) != robot.dof()) {
    throw Error(spec.path + ": /problems/neutral_q: expected " + std::to_string(robot.dof()) +
                " joint values for robot '" + robot.name() + "', got " +
                std::to_string(given.size()));
  }
  const std::map<std::string, Eigen::VectorXd>& named = robot.namedStates();
  const bool has_named = named.count("ready") > 0 || named.count("home") > 0;
  const std::vector<double>* values = nullptr;
  if (!given.empty()) {
    values = &given;
  } else if (!has_named && robot.dof() == static_cast<int>(kUr5eNeutralQ.size())) {
    values = &kUr5eNeutralQ;
  } else {
    return robot.neutralConfiguration();
  }
  const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(values->data(), robot.dof());
  return q.cwiseMax(robot.lowerLimits()).cwiseMin(robot.upperLimits());
}

std::vector<Problem> sampleProblems(const Spec& spec, const AssembledScene& scene,
                                    const RobotModel& robot, CollisionWorld& world, uint64_t seed,
                                    const ProblemSettings& settings, Rejections& rejections,
                                    CollisionChecker* screen) {
  Rng rng(seed);
  world.setObstacles(scene.scene.obstacles);
  if (screen != nullptr) screen->setObstacles(scene.scene.obstacles);
  const Eigen::VectorXd neutral = neutralStart(spec, robot);
  const bool neutral_free = configurationFree(world, screen, neutral, spec.problems.clearance_m);
  std::vector<Problem> problems;
  const int budget = settings.count * settings.tries_per_problem;
  for (int attempt = 0; attempt < budget && static_cast<int>(problems.size()) < settings.count;
       ++attempt) {
    const std::optional<Goal> goal =
        sampleGoal(spec, scene, robot, neutral, world, screen, rng, rejections, "");
    if (!goal) continue;
    const double total = spec.problems.start_neutral + spec.problems.start_target;
    const bool from_neutral = uniform01(rng) * total < spec.problems.start_neutral;
    Problem p;
    if (from_neutral) {
      if (!neutral_free) {
        ++rejections["start:neutral:in_collision"];
        continue;
      }
      p.start = neutral;
      p.start_kind = "neutral";
    } else {
      const std::optional<Goal> start =
          sampleGoal(spec, scene, robot, neutral, world, screen, rng, rejections, goal->target);
      if (!start) {
        ++rejections["start:target:failed"];
        continue;
      }
      p.start = start->q;
      p.start_kind = "target:" + start->target;
    }
    const bool trivial = !spec.problems.keep_trivial &&
                         ((screen != nullptr &&
                           screen->segmentFree(p.start, goal->q, settings.check_resolution_rad)) ||
                          world.segmentFree(p.start, goal->q, settings.check_resolution_rad));
    if (trivial) {
      ++rejections["problem:trivial"];
      continue;
    }
    p.goal = goal->q;
    p.goal_pose = goal->pose;
    p.target_region = goal->target;
    p.family = spec.name;
    p.problem_index = static_cast<int64_t>(problems.size());
    p.seed = static_cast<int64_t>(seed & 0x7FFFFFFFFFFFFFFFULL);
    problems.push_back(std::move(p));
  }
  return problems;
}

namespace {

int64_t ensureSpec(db::Database& db, const Spec& spec, int64_t run_id, const std::string& text) {
  const std::string hash = contentHash(text);
  {
    db::Statement find = db.prepare("SELECT id FROM specs WHERE hash = ?1");
    find.bind(1, hash);
    if (find.step()) return find.columnInt64(0);
  }
  db::Statement st = db.prepare(
      "INSERT INTO specs (run_id, name, family, split, json, hash) VALUES (?1, ?2, ?3, ?4, ?5, "
      "?6)");
  st.bind(1, run_id);
  st.bind(2, spec.name);
  st.bind(3, spec.name);
  st.bind(4, spec.split);
  st.bind(5, spec.json.dump());
  st.bind(6, hash);
  st.run();
  return db.lastInsertId();
}

}  // namespace

GenerateReport generateShard(const GenerateSettings& settings, const RobotModel& robot,
                             const Progress& progress) {
  const Spec spec = loadSpec(settings.spec_path);
  if (settings.split != "train" && settings.split != "val" && settings.split != "heldout") {
    throw Error("--split " + settings.split + ": expected train, val or heldout");
  }
  if (spec.split == "heldout" && settings.split != "heldout") {
    throw Error(
        settings.spec_path + ": '" + spec.name + "' is a held-out family; generating " +
        settings.split +
        " data from it is refused (held-out specs only make evaluation suites: --split heldout)");
  }
  if (spec.split != "heldout" && settings.split == "heldout") {
    throw Error(settings.spec_path + ": '" + spec.name +
                "' is a training family; held-out data must come from scenes/heldout/");
  }
  if (settings.scenes < 0 || settings.problems_per_scene < 1) {
    throw Error("--scenes must be >= 0 and --problems-per-scene >= 1");
  }
  const std::string spec_text = spec.json.dump();
  // Every setting of the field list, the settings' hash, and the job around them.
  nlohmann::json job = fmp::settings::toJson(settings);
  job["settings_hash"] = fmp::settings::hash(settings);
  job["spec"] = settings.spec_path;
  job["spec_name"] = spec.name;
  const std::string spec_hash = contentHash(spec_text);
  job["spec_hash"] = spec_hash;
  job["scenes"] = settings.scenes;
  job["robot"] = robot.name();
  job["urdf_hash"] = contentHash(robot.urdfText());
  // How a goal pose becomes the goal configuration (a redundant arm has many): damped least
  // squares from the neutral start, its first solution within tolerance; a solution in collision
  // rejects the pose (sampleGoal).
  job["goal_ik"] = "first IK solution from the neutral start; in collision rejects the pose";
  db::Database db = db::Database::open(settings.out);
  // A resumed job must use the same robot and settings as the rows already there; a setting its
  // run did not store (added since) counts as that setting's default. Runs' settings records are
  // kept as written, so a run from before schema v9 holds its hashes as bare digits.
  {
    db::Statement prior = db.prepare(
        "SELECT settings_json FROM runs WHERE kind = 'generate' AND json_extract(settings_json, "
        "'$.spec_hash') IN (?1, ?3) "
        "AND json_extract(settings_json, '$.seed') = ?2 ORDER BY id DESC LIMIT 1");
    prior.bind(1, spec_hash);
    prior.bind(2, static_cast<int64_t>(settings.seed));
    prior.bind(3, hashDigits(spec_hash));
    if (prior.step()) {
      const nlohmann::json old = nlohmann::json::parse(prior.columnText(0));
      std::optional<std::string> differs = fmp::settings::firstDifference(old, settings);
      const nlohmann::json old_urdf = old.value("urdf_hash", nlohmann::json());
      if (!differs &&
          !(old_urdf.is_string() && canonicalHash(old_urdf.get<std::string>()) == job["urdf_hash"]))
        differs =
            "urdf_hash = " + old_urdf.dump() + "; this run asks for " + job["urdf_hash"].dump();
      if (differs)
        throw Error(settings.out + ": already holds scenes of '" + spec.name + "' with seed " +
                    std::to_string(settings.seed) + " made with " + *differs +
                    " (use another --out or the same settings)");
    }
  }
  GenerateReport report;
  report.run_id = db::beginRun(
      db,
      {"generate", static_cast<int64_t>(settings.seed & 0x7FFFFFFFFFFFFFFFULL), job.dump(), ""});
  const auto start = std::chrono::steady_clock::now();
  try {
    int64_t spec_id = 0, robot_id = 0;
    {
      db::Transaction tx(db);
      spec_id = ensureSpec(db, spec, report.run_id, spec_text);
      robot_id = ensureRobot(db, robot, report.run_id);
      tx.commit();
    }
    CollisionWorld world(robot);
    SphereChecker screen(robot);
    const uint64_t family_key = fnv1a64(spec.name);
    for (int i = 0; i < settings.scenes; ++i) {
      const uint64_t scene_seed =
          deriveSeed(settings.seed, {family_key, static_cast<uint64_t>(i)}) & 0x7FFFFFFFFFFFFFFFULL;
      {
        db::Statement exists = db.prepare(
            "SELECT count(*) FROM scenes WHERE spec_id = ?1 AND seed = ?2 AND scene_index = ?3");
        exists.bind(1, spec_id);
        exists.bind(2, static_cast<int64_t>(scene_seed));
        exists.bind(3, static_cast<int64_t>(i));
        exists.step();
        if (exists.columnInt64(0) > 0) {
          ++report.scenes_skipped;
          if (progress) progress(i + 1, settings.scenes, report.problems_written);
          continue;
        }
      }
      AssembledScene assembled;
      std::vector<Problem> problems;
      Rejections rejections;
      std::string placement_failure;
      for (int retry = 0; retry <= settings.scene_retries && problems.empty(); ++retry) {
        const uint64_t s =
            retry == 0 ? scene_seed : deriveSeed(scene_seed, {static_cast<uint64_t>(retry)});
        try {
          assembled = assembleScene(spec, s, settings.scene);
        } catch (const PlacementError& e) {
          // A crowded sample of the family: the next sub-seed, like a scene without problems.
          ++rejections["scene:placement_failed"];
          placement_failure = e.what();
          continue;
        }
        for (const auto& [k, v] : assembled.rejections) rejections[k] += v;
        ProblemSettings ps = settings.problems;
        ps.count = settings.problems_per_scene;
        problems = sampleProblems(spec, assembled, robot, world, deriveSeed(s, {0x9B0B1E5ULL}), ps,
                                  rejections, &screen);
        if (problems.empty()) ++rejections["scene:no_problem_found"];
      }
      for (const auto& [k, v] : rejections) report.rejections[k] += v;
      if (problems.empty()) {
        std::string counts;
        for (const auto& [k, v] : rejections)
          counts += (counts.empty() ? "" : ", ") + k + " " + std::to_string(v);
        const std::string why =
            settings.spec_path + ": scene " + std::to_string(i) + ": no valid problem in " +
            std::to_string(settings.scene_retries + 1) + " scene samples (rejections: " + counts +
            ")" +
            (placement_failure.empty() ? "" : "; last placement failure: " + placement_failure);
        ++report.scenes_barren;
        const int yielded = report.scenes_written + report.scenes_skipped;
        if (!settings.skip_barren_scenes ||
            (report.scenes_barren >= kBarrenScenesTolerated && report.scenes_barren > yielded) ||
            (i + 1 == settings.scenes && yielded == 0)) {
          throw Error(
              why + "; " + std::to_string(report.scenes_barren) + " of " +
              std::to_string(report.scenes_barren + yielded) +
              " scenes so far had none (the spec's targets or objects leave no valid start/goal)");
        }
        spdlog::warn("{}; skipped", why);
        if (progress) progress(i + 1, settings.scenes, report.problems_written);
        continue;
      }
      assembled.scene.metadata["rejections"] = rejections;
      assembled.scene.metadata["problems_found"] = problems.size();
      db::Transaction tx(db);
      const int64_t scene_id = insertScene(db, report.run_id, spec_id,
                                           static_cast<int64_t>(scene_seed), i, assembled.scene);
      for (Problem& p : problems) {
        p.scene_id = scene_id;
        p.robot_id = robot_id;
        p.split = settings.split;
        insertProblem(db, report.run_id, p);
      }
      tx.commit();
      ++report.scenes_written;
      report.problems_written += static_cast<int>(problems.size());
      if (progress) progress(i + 1, settings.scenes, report.problems_written);
      // Between scenes: each one is committed whole or not at all.
      if (i + 1 < settings.scenes)
        throwIfShutdown("after scene " + std::to_string(i + 1) + " of " +
                        std::to_string(settings.scenes));
    }
  } catch (const Interrupted&) {
    db::endRun(db, report.run_id, "interrupted");
    throw;
  } catch (...) {
    try {
      db::endRun(db, report.run_id, "failed");
    } catch (...) {
    }
    throw;
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  db::endRun(db, report.run_id, "done");
  return report;
}

}  // namespace fmp::generator
