// `fmp view`: the page's data (meshes, per-frame link poses, candidate verdicts) and its files.
#include "fmp/evaluator/view.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "fmp/core/collision_checker.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/core/tessellate.h"
#include "fmp/core/version.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"
#include "fmp/evaluator/best_of_n.h"
#include "fmp/evaluator/evaluate.h"
#include "fmp/evaluator/metrics.h"
#include "fmp/evaluator/planners.h"
#include "fmp/generator/point_cloud.h"
#include "fmp/generator/scene_store.h"
#include "fmp/policy/policy.h"

namespace fmp::evaluator {
namespace {

using nlohmann::json;

constexpr int kMaxProblemPaths = 8;  ///< paths a --problem page animates side by side

std::string base64(const void* data, size_t size) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t a = p[i], b = i + 1 < size ? p[i + 1] : 0, c = i + 2 < size ? p[i + 2] : 0;
    const uint32_t v = (a << 16) | (b << 8) | c;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < size ? kAlphabet[v & 63] : '=';
  }
  return out;
}

/// Little-endian typed arrays as base64 (the page decodes them into Float32Array / Uint32Array).
template <class T>
std::string packed(const std::vector<T>& values) {
  return base64(values.data(), values.size() * sizeof(T));
}

json meshJson(const TriangleMesh& mesh) {
  std::vector<float> positions;
  positions.reserve(mesh.vertices.size() * 3);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(v[k]));
  }
  std::vector<uint32_t> indices;
  indices.reserve(mesh.faces.size() * 3);
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(f[k]));
  }
  return {{"vertices", mesh.vertices.size()},
          {"triangles", mesh.faces.size()},
          {"positions", packed(positions)},
          {"indices", packed(indices)}};
}

/// The robot as the page draws it: one mesh per link with collision geometry, in the link frame.
struct RobotDrawing {
  const RobotModel& robot;
  std::vector<int> links;  ///< link indices with geometry, in the order of the page's link list
  json toJson() const {
    json out{{"name", robot.name()},
             {"dof", robot.dof()},
             {"joints", robot.chainJointNames()},
             {"links", json::array()}};
    for (int l : links) {
      const Link& link = robot.links()[static_cast<size_t>(l)];
      TriangleMesh mesh;
      for (const PlacedShape& s : link.collision)
        appendTransformed(mesh, tessellate(s.shape), s.parent_T_shape);
      json m = meshJson(mesh);
      m["name"] = link.name;
      out["links"].push_back(std::move(m));
    }
    return out;
  }
};

/// Per-joint steps of at most `step` between consecutive frames; `waypoint_frames` gets the frame
/// of each waypoint.
JointPath densify(const JointPath& path, double step, std::vector<int>& waypoint_frames) {
  JointPath frames;
  waypoint_frames.clear();
  for (size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {
      const Eigen::VectorXd d = path[i] - path[i - 1];
      const int n = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / step - 1e-9)));
      for (int k = 1; k < n; ++k) frames.push_back(path[i - 1] + d * (static_cast<double>(k) / n));
    }
    waypoint_frames.push_back(static_cast<int>(frames.size()));
    frames.push_back(path[i]);
  }
  return frames;
}

void appendTip(const RobotModel& robot, const KinematicsData& kin, std::vector<float>& tip) {
  const Eigen::Vector3d p = endEffectorPose(robot, kin).translation();
  for (int k = 0; k < 3; ++k) tip.push_back(static_cast<float>(p[k]));
}

/// The tool position at every configuration of `path` (base frame).
std::vector<float> tipTrace(const RobotModel& robot, const JointPath& path) {
  KinematicsData kin(robot);
  std::vector<float> tip;
  tip.reserve(path.size() * 3);
  for (const Eigen::VectorXd& q : path) {
    forwardKinematicsUnchecked(robot, kin, q);
    appendTip(robot, kin, tip);
  }
  return tip;
}

/// One FK pass over the frames: 12 floats per drawn link and frame (the rotation's columns, then
/// the translation, base frame) and the tip trace.
struct FramePoses {
  std::vector<float> links;
  std::vector<float> tip;
};
FramePoses framePoses(const RobotDrawing& drawing, const JointPath& frames) {
  KinematicsData kin(drawing.robot);
  FramePoses out;
  out.links.reserve(frames.size() * drawing.links.size() * 12);
  out.tip.reserve(frames.size() * 3);
  for (const Eigen::VectorXd& q : frames) {
    forwardKinematicsUnchecked(drawing.robot, kin, q);
    for (int l : drawing.links) {
      const Eigen::Isometry3d& T = kin.base_T_link[static_cast<size_t>(l)];
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) out.links.push_back(static_cast<float>(T.linear()(r, c)));
      }
      for (int r = 0; r < 3; ++r) out.links.push_back(static_cast<float>(T.translation()[r]));
    }
    appendTip(drawing.robot, kin, out.tip);
  }
  return out;
}

/// A path the page animates: link poses per frame, the tip trace, where the waypoints are.
json motionJson(const RobotDrawing& drawing, const JointPath& path, double step) {
  // Long paths get coarser frames so a page stays a few MB (at most ~2,000 frames).
  double length = 0;
  for (size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).cwiseAbs().maxCoeff();
  const double frame_step = std::max(step, length / 2000.0);
  std::vector<int> waypoint_frames;
  const JointPath frames = densify(path, frame_step, waypoint_frames);
  const FramePoses poses = framePoses(drawing, frames);
  return {{"frames", frames.size()},
          {"waypoints", path.size()},
          {"waypoint_frames", waypoint_frames},
          {"poses", packed(poses.links)},
          {"tip", packed(poses.tip)}};
}

JointPath pathOf(const Eigen::MatrixXd& q) {
  JointPath path;
  for (Eigen::Index r = 0; r < q.rows(); ++r) path.push_back(q.row(r).transpose());
  return path;
}

std::optional<Eigen::MatrixXd> storedWaypoints(db::Database& db, int64_t trajectory_id,
                                               const std::string& where) {
  db::Statement st =
      db.prepare("SELECT waypoints, waypoints_shape FROM trajectories WHERE id = ?1");
  st.bind(1, trajectory_id);
  if (!st.step()) throw Error(where + ": no trajectory " + std::to_string(trajectory_id));
  if (st.columnIsNull(0)) return std::nullopt;
  return db::decodeF64Matrix(st.columnBlob(0), st.columnText(1), "trajectories.waypoints");
}

/// One eval run's row for the task.
struct TaskRow {
  int64_t eval_run_id{0};
  std::string planner;
  std::string status;
  bool success{false};
  double time_s{0};
  std::optional<int64_t> trajectory_id;
  json details;
  json settings;
  json run_settings;  ///< the runs row's (workers, torch threads, machine)
};

std::vector<TaskRow> taskRows(db::Database& results, const std::string& path, int64_t task) {
  db::Statement st = results.prepare(
      "SELECT e.id, e.planner, r.status, r.success_5cm, r.time_s, r.trajectory_id, r.details_json, "
      "e.settings_json, ru.settings_json "
      "FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id LEFT JOIN runs ru ON ru.id = "
      "r.run_id "
      "WHERE r.problem_id = ?1 ORDER BY e.id");
  st.bind(1, task);
  std::vector<TaskRow> rows;
  while (st.step()) {
    TaskRow r;
    r.eval_run_id = st.columnInt64(0);
    r.planner = st.columnText(1);
    r.status = st.columnText(2);
    r.success = st.columnInt64(3) != 0;
    r.time_s = st.columnIsNull(4) ? 0.0 : st.columnDouble(4);
    if (!st.columnIsNull(5)) r.trajectory_id = st.columnInt64(5);
    r.details = st.columnIsNull(6) ? json::object() : json::parse(st.columnText(6));
    r.settings = json::parse(st.columnText(7));
    r.run_settings = st.columnIsNull(8) ? json::object() : json::parse(st.columnText(8));
    if (r.settings.value("study", std::string("table")) == "diversity") continue;
    rows.push_back(std::move(r));
  }
  if (rows.empty())
    throw Error(path + ": task " + std::to_string(task) +
                " has no eval results (see `fmp db query " + path +
                " \"SELECT DISTINCT problem_id FROM eval_results\"`)");
  return rows;
}

/// An fmp-N run's planner spec and settings as its eval run stores them, to draw its candidates
/// again: on the CPU, and without repair (the fan is what was drawn; repair works on it after).
PlannerSettings fanPlannerOf(const json& js, const std::string& model_path) {
  PlannerSettings p = readPlannerSettings(js, "eval run settings");
  p.spec.repair = false;
  p.config.device = "cpu";
  p.config.model_path = model_path;
  return p;
}

}  // namespace

std::string viewerAssetsDir() {
  if (const char* dir = std::getenv("FMP_VIEWER_DIR")) return dir;
  return FMP_VIEWER_DIR;
}

json buildViewData(const ViewOptions& o, ViewSummary* summary) {
  ViewSummary local;
  ViewSummary& sum = summary ? *summary : local;
  const int given = (o.scene_id > 0) + (o.problem_id > 0) + (o.trajectory_id > 0) + (o.task > 0);
  if (given != 1)
    throw Error("fmp view: give exactly one of --scene, --problem, --trajectory and --task");
  const std::string results_path = o.results_path.empty() ? o.db_path : o.results_path;
  // An eval task's scene, problem and robot come from the results file too: it holds its own copy
  // of every suite it evaluated, and a merge may have moved ids relative to the suite file.
  const std::string& scene_db_path = o.task > 0 ? results_path : o.db_path;
  db::Database db = db::Database::open(scene_db_path, db::OpenMode::ReadOnly);

  // What is shown: the problem (if any) and its scene.
  int64_t problem_id = o.problem_id > 0 ? o.problem_id : o.task;
  std::optional<Eigen::MatrixXd> one_trajectory;
  std::string one_planner;
  if (o.trajectory_id > 0) {
    db::Statement st =
        db.prepare("SELECT problem_id, planner, status FROM trajectories WHERE id = ?1");
    st.bind(1, o.trajectory_id);
    if (!st.step())
      throw Error(scene_db_path + ": no trajectory " + std::to_string(o.trajectory_id));
    problem_id = st.columnInt64(0);
    one_planner = st.columnText(1) + " (" + st.columnText(2) + ")";
    one_trajectory = storedWaypoints(db, o.trajectory_id, scene_db_path);
    if (!one_trajectory)
      throw Error(scene_db_path + ": trajectory " + std::to_string(o.trajectory_id) +
                  " has no waypoints");
  }
  std::optional<db::Database> results_db;
  std::vector<TaskRow> rows;
  if (o.task > 0) {
    results_db.emplace(db::Database::open(results_path, db::OpenMode::ReadOnly));
    rows = taskRows(*results_db, results_path, o.task);
  }
  std::optional<generator::Problem> problem;
  int64_t scene_id = o.scene_id;
  if (problem_id > 0) {
    db::Statement st = db.prepare("SELECT 1 FROM problems WHERE id = ?1");
    st.bind(1, problem_id);
    if (!st.step()) throw Error(scene_db_path + ": no problem " + std::to_string(problem_id));
    problem = generator::loadProblem(db, problem_id);
    scene_id = problem->scene_id;
  }
  {
    db::Statement st = db.prepare("SELECT 1 FROM scenes WHERE id = ?1");
    st.bind(1, scene_id);
    if (!st.step()) throw Error(scene_db_path + ": no scene " + std::to_string(scene_id));
  }
  const generator::Scene scene = generator::loadScene(db, scene_id);

  // The robot: --urdf, else the one stored with the problem (or the database's only one).
  std::optional<RobotModel> robot;
  std::optional<int64_t> robot_id;
  if (problem) robot_id = problem->robot_id;
  if (!robot_id) robot_id = generator::soleRobotId(db);
  if (!o.urdf.empty()) {
    robot = RobotModel::fromUrdfFile(o.urdf);
  } else if (robot_id) {
    robot = generator::loadStoredRobot(db, *robot_id);
  }
  if (problem && !robot)
    throw Error(scene_db_path + ": no robot stored for problem " + std::to_string(problem_id) +
                "; give --urdf");
  if (problem && robot->dof() != problem->start.size()) {
    throw Error("--urdf " + o.urdf + ": robot has " + std::to_string(robot->dof()) +
                " joints but problem " + std::to_string(problem_id) + " has " +
                std::to_string(problem->start.size()));
  }

  json data{{"format", "fmp-view/1"}, {"code_version", codeVersion()}, {"db", scene_db_path},
            {"scene_id", scene_id},   {"family", scene.family},        {"notes", json::array()}};
  const TriangleMesh surface =
      scene.mesh.faces.empty() ? generator::obstaclesMesh(scene.obstacles) : scene.mesh;
  data["scene"] = meshJson(surface);
  data["scene"]["obstacles"] = scene.obstacles.size();
  if (o.points && !scene.points.empty()) {
    std::vector<float> pts;
    for (const Eigen::Vector3f& p : scene.points) pts.insert(pts.end(), {p.x(), p.y(), p.z()});
    data["points"] = {{"count", scene.points.size()}, {"positions", packed(pts)}};
  }
  data["motions"] = json::array();
  auto note = [&](const std::string& text) {
    data["notes"].push_back(text);
    sum.notes.push_back(text);
  };

  std::optional<RobotDrawing> drawing;
  if (robot) {
    drawing.emplace(RobotDrawing{*robot, {}});
    for (size_t l = 0; l < robot->links().size(); ++l) {
      if (!robot->links()[l].collision.empty()) drawing->links.push_back(static_cast<int>(l));
    }
    data["robot"] = drawing->toJson();
    if (!problem)
      data["start"] = motionJson(*drawing, {robot->neutralConfiguration()}, o.frame_step_rad);
  }
  if (problem) {
    data["problem_id"] = problem_id;
    data["start"] = motionJson(*drawing, {problem->start}, o.frame_step_rad);
    data["goal"] = motionJson(*drawing, {problem->goal}, o.frame_step_rad);
    const Eigen::Vector3d g = problem->goal_pose.translation();
    data["goal_tip"] = {g.x(), g.y(), g.z()};
  }
  auto addMotion = [&](const std::string& label, const JointPath& path, json info) {
    json m = motionJson(*drawing, path, o.frame_step_rad);
    m["label"] = label;
    m["info"] = std::move(info);
    data["motions"].push_back(std::move(m));
    ++sum.motions;
  };

  if (one_trajectory) {
    addMotion(one_planner, pathOf(*one_trajectory), {{"trajectory_id", o.trajectory_id}});
  } else if (o.problem_id > 0) {
    db::Statement st = db.prepare(
        "SELECT id, planner, status FROM trajectories WHERE problem_id = ?1 AND waypoints IS NOT "
        "NULL ORDER BY id");
    st.bind(1, problem_id);
    int stored = 0;
    while (st.step()) {
      if (++stored > kMaxProblemPaths) continue;
      const int64_t id = st.columnInt64(0);
      addMotion(st.columnText(1) + " (" + st.columnText(2) + ")",
                pathOf(*storedWaypoints(db, id, scene_db_path)), {{"trajectory_id", id}});
    }
    if (stored > kMaxProblemPaths) {
      note("problem " + std::to_string(problem_id) + " has " + std::to_string(stored) +
           " stored trajectories; the first " + std::to_string(kMaxProblemPaths) +
           " by id are shown (--trajectory ID shows any one)");
    }
    if (sum.motions == 0)
      note("problem " + std::to_string(problem_id) +
           " has no stored trajectory: start and goal only");
  } else if (o.task > 0) {
    if (!o.planners.empty()) {
      std::vector<TaskRow> kept;
      for (TaskRow& r : rows) {
        if (std::find(o.planners.begin(), o.planners.end(), r.planner) != o.planners.end())
          kept.push_back(std::move(r));
      }
      if (kept.empty()) {
        std::string have;
        for (const TaskRow& r : rows) have += (have.empty() ? "" : ", ") + r.planner;
        throw Error(results_path + ": task " + std::to_string(o.task) +
                    " has no row of the planners asked for (it has " + have + ")");
      }
      rows = std::move(kept);
    }
    data["task"] = {{"results", results_path}, {"problem_id", o.task}, {"planners", json::array()}};
    std::map<std::string, int> seen;
    for (const TaskRow& r : rows) ++seen[r.planner];
    for (const TaskRow& r : rows) {
      const std::string label =
          seen[r.planner] > 1 ? r.planner + " (eval run " + std::to_string(r.eval_run_id) + ")"
                              : r.planner;
      json info{{"eval_run_id", r.eval_run_id},
                {"status", r.status},
                {"success", r.success},
                {"time_s", r.time_s}};
      data["task"]["planners"].push_back({{"label", label},
                                          {"status", r.status},
                                          {"success", r.success},
                                          {"time_s", r.time_s},
                                          {"path", r.trajectory_id.has_value()}});
      if (!r.trajectory_id) continue;
      const std::optional<Eigen::MatrixXd> q =
          storedWaypoints(*results_db, *r.trajectory_id, results_path);
      if (!q) continue;
      info["trajectory_id"] = *r.trajectory_id;
      addMotion(label, pathOf(*q), info);
    }

    // The fan: the first policy run with N >= 2, its candidates drawn again from its settings.
    const TaskRow* fan = nullptr;
    for (const TaskRow& r : rows) {
      if (r.settings.value("kind", std::string()) == "fmp" &&
          r.settings.value("candidates", 1) >= 2) {
        fan = &r;
        break;
      }
    }
    if (o.fans && fan) {
      const json model = fan->settings.value("model", json::object());
      std::string model_path = o.model.empty() ? model.value("path", std::string()) : o.model;
      bool ok = true;
      if (model_path.empty() || !std::filesystem::exists(model_path)) {
        note("no candidate fan: the model of eval run " + std::to_string(fan->eval_run_id) + " ('" +
             model_path + "') is not here; give --model");
        ok = false;
      } else if (o.model.empty()) {
        const std::string hash =
            policy::readModelMetadata(model_path).value("file_hash", std::string());
        if (hash != canonicalHash(model.value("file_hash", hash))) {  // bare in pre-v9 runs
          note("no candidate fan: " + model_path + " has changed since eval run " +
               std::to_string(fan->eval_run_id) + " (file " + hash + ", the run's " +
               model.value("file_hash", std::string()) + "); give --model to draw with it anyway");
          ok = false;
        }
      }
      if (ok) {
        CollisionWorld judge(*robot);
        judge.setObstacles(scene.obstacles);
        std::unique_ptr<CollisionChecker> spheres;
        const PlannerSettings stored = fanPlannerOf(fan->settings, model_path);
        const PlannerSpec& spec = stored.spec;
        if (spec.checker == CheckerKind::Spheres) {
          spheres = makeChecker(CheckerKind::Spheres, *robot);
          spheres->setObstacles(scene.obstacles);
        }
        TaskWorld world{judge, spheres ? *spheres : static_cast<CollisionChecker&>(judge)};
        WorkerResources resources;
        resources.robot = &*robot;
        // The run's matrix-product thread count: OpenBLAS sums in another order with another count,
        // and 128 roll-out steps turn that into different candidates.
        const json& rs = fan->run_settings;
        policy::setTorchThreads(torchThreadsFor(
            rs.value("torch_threads", 0), rs.value("/machine/hardware_threads"_json_pointer, 1),
            rs.value("workers", 1)));
        if (const std::string device = fan->settings.value("device", std::string("cpu"));
            device != "cpu") {
          note("eval run " + std::to_string(fan->eval_run_id) + " sampled on " + device +
               "; the fan is drawn on the CPU, so it may differ");
        }
        std::unique_ptr<Planner> planner = makeBuiltinPlanner(spec, stored.config, resources);
        Task task;
        task.problem_id = o.task;
        task.scene_id = scene_id;
        task.family = problem->family;
        task.start = problem->start;
        task.goal = problem->goal;
        task.goal_pose = problem->goal_pose;
        task.scene_points = &scene.points;
        task.seed =
            deriveSeed(fan->settings.value("seed", uint64_t{0}), {static_cast<uint64_t>(o.task)});
        const std::vector<JointPath> candidates = planner->drawnCandidates(task, world);

        const BestOfNSettings& rule = stored.config.best_of_n;
        const GoalTolerance& tol = rule.goal;
        BatchOptions batch;
        batch.clearance_m = rule.safety_distance_m;
        batch.include_self = rule.include_self;
        batch.stop_at_first = true;
        KinematicsData kin(*robot);
        const int chosen = fan->details.value("chosen", -1);
        json items = json::array();
        int valid = 0, colliding = 0, missed = 0;
        for (const JointPath& c : candidates) {
          const int goal_wp = firstGoalWaypoint(*robot, kin, c, problem->goal_pose, tol);
          const size_t last = goal_wp >= 0 ? static_cast<size_t>(goal_wp) : c.size() - 1;
          // Best-of-N's rule, judged by Bullet: a waypoint out of limits, in collision or nearer
          // than the run's safety distance is costly.
          int first_collision = -1;
          std::vector<Eigen::VectorXd> waypoints;
          for (size_t t = 1; t <= last && first_collision < 0; ++t) {
            if (!withinLimits(*robot, c[t]))
              first_collision = static_cast<int>(t);
            else
              waypoints.push_back(c[t]);
          }
          const BatchResult b = judge.checkBatch(waypoints, batch);
          if (b.first_flagged >= 0 &&
              (first_collision < 0 || b.first_flagged + 1 < first_collision))
            first_collision = b.first_flagged + 1;
          const char* verdict = goal_wp < 0            ? "goal_missed"
                                : first_collision >= 0 ? "collision"
                                                       : "valid";
          valid += goal_wp >= 0 && first_collision < 0;
          colliding += goal_wp >= 0 && first_collision >= 0;
          missed += goal_wp < 0;
          items.push_back({{"verdict", verdict},
                           {"goal_waypoint", goal_wp},
                           {"first_collision", first_collision},
                           {"tip", packed(tipTrace(*robot, c))}});
        }
        // Is this the fan the run chose from? Its chosen candidate is the stored path's prefix.
        json matches = nullptr;
        const TaskRow& fr = *fan;
        const bool repaired =
            fr.details.contains("repair") && fr.details["repair"].value("repaired", false);
        if (repaired) {
          note("the stored path is the optimiser's repair of candidate " +
               fr.details["repair"].value("candidate", json(-1)).dump() +
               ", so it cannot tell whether this fan is the run's");
        } else if (chosen >= 0 && chosen < static_cast<int>(candidates.size()) &&
                   fr.trajectory_id) {
          if (const std::optional<Eigen::MatrixXd> q =
                  storedWaypoints(*results_db, *fr.trajectory_id, results_path)) {
            // The stored path is the chosen candidate up to its goal waypoint (then goal
            // completion).
            const JointPath& c = candidates[static_cast<size_t>(chosen)];
            const int goal_wp = items[static_cast<size_t>(chosen)]["goal_waypoint"].get<int>();
            const size_t n = goal_wp >= 0 ? static_cast<size_t>(goal_wp) + 1 : c.size();
            bool same = static_cast<size_t>(q->rows()) >= n;
            for (size_t t = 0; t < n && same; ++t)
              same =
                  (q->row(static_cast<Eigen::Index>(t)).transpose() - c[t]).cwiseAbs().maxCoeff() <
                  1e-9;
            matches = same;
          }
        }
        sum.chosen_matches = matches;
        sum.candidates = static_cast<int>(candidates.size());
        sum.fan_planner = fan->planner;
        data["fan"] = {{"planner", fan->planner},
                       {"eval_run_id", fan->eval_run_id},
                       {"model", model_path},
                       {"chosen", chosen},
                       {"chosen_matches", matches},
                       {"safety_distance_m", batch.clearance_m},
                       {"valid", valid},
                       {"collision", colliding},
                       {"goal_missed", missed},
                       {"candidates", std::move(items)}};
        if (matches == json(false)) {
          note(
              "the re-drawn candidates differ from the run's (its chosen candidate is not the "
              "stored path): the fan is "
              "the model's, not necessarily the one the run selected from");
        }
      }
    } else if (o.fans) {
      note("no candidate fan: no fmp-N run with N >= 2 on this task");
    }
  }
  return data;
}

ViewSummary writeView(const ViewOptions& options) {
  const std::filesystem::path assets =
      options.assets_dir.empty() ? viewerAssetsDir() : options.assets_dir;
  const std::filesystem::path three = assets / "node_modules" / "three" / "build" / "three.min.js";
  for (const std::filesystem::path& f :
       {assets / "index.html", assets / "view.js", assets / "loader.js", three}) {
    if (!std::filesystem::exists(f)) {
      throw Error(f.string() +
                  ": missing; the viewer needs it (scripts/setup.sh installs three.js with npm ci "
                  "in viewer/)");
    }
  }
  ViewSummary summary;
  const json data = buildViewData(options, &summary);
  const std::filesystem::path out = options.out_dir;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error("--out " + options.out_dir + ": cannot create the folder: " + ec.message());
  {
    std::ofstream f(out / "data.js", std::ios::binary);
    f << "window.FMP_VIEW = " << data.dump() << ";\n";
    if (!f) throw Error((out / "data.js").string() + ": cannot write");
  }
  for (const std::filesystem::path& f :
       {assets / "index.html", assets / "view.js", assets / "loader.js", three}) {
    std::filesystem::copy_file(f, out / f.filename(),
                               std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) throw Error((out / f.filename()).string() + ": cannot write: " + ec.message());
  }
  for (const char* name : {"index.html", "data.js", "view.js", "loader.js", "three.min.js"})
    summary.bytes += std::filesystem::file_size(out / name);
  summary.index_path = (out / "index.html").string();
  return summary;
}

}  // namespace fmp::evaluator
