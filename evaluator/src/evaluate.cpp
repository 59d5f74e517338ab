// The evaluation runner: suite copy, eval runs, worker threads, one writer, per-task rows.
#include "fmp/evaluator/evaluate.h"

#include <spdlog/spdlog.h>
#include <sys/utsname.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/job_runner.h"
#include "fmp/core/rng.h"
#include "fmp/core/shutdown.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"
#include "fmp/db/merge.h"
#include "fmp/db/provenance.h"
#include "fmp/db/rows.h"
#include "fmp/evaluator/diversity.h"
#include "fmp/evaluator/suite.h"
#include "fmp/expert/planner.h"
#include "fmp/generator/scene_store.h"
#include "fmp/policy/policy.h"

namespace fmp::evaluator {
namespace {

struct SceneData {
  std::vector<Obstacle> obstacles;
  std::vector<Eigen::Vector3f> points;
};

struct LoadedTask {
  Task task;
  int position{0};
};

struct EvalRun {
  PlannerSpec spec;
  bool diversity{false};
  std::string label;
  int64_t id{0};
  std::vector<size_t> pending;  // indices into tasks
  std::map<int64_t, int>
      retried;  // problem id -> error attempts so far, for pending tasks whose row is `error`
};

struct Job {
  size_t run;   // index into runs
  size_t task;  // index into tasks
};

struct Finished {
  Job job;
  TaskStatus status{TaskStatus::Error};
  double time_s{0.0};
  PlannerOutput output;
  bool measured{false};
  PathMetrics metrics;
  DiversityResult diversity;
  std::string error;
};

/// Non-finite numbers (an uncapped clearance) cross as null.
nlohmann::json number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
double number(const nlohmann::json& j) {
  return j.is_null() ? std::numeric_limits<double>::infinity() : j.get<double>();
}

/// A path's first collision as stored in eval_results.details_json ("first_contact") and as it
/// crosses from a worker process; null when there is none.
nlohmann::json contactJson(const FirstContact& c) {
  if (!c.found) return nullptr;
  return {{"waypoint", c.waypoint}, {"on_segment", c.on_segment},
          {"fraction", c.fraction}, {"self", c.self},
          {"link", c.link},         {"other", c.other},
          {"depth_m", c.depth_m}};
}

FirstContact contactFromJson(const nlohmann::json& j) {
  FirstContact c;
  if (j.is_null()) return c;
  c.found = true;
  c.waypoint = j.at("waypoint").get<int>();
  c.on_segment = j.at("on_segment").get<bool>();
  c.fraction = j.at("fraction").get<double>();
  c.self = j.at("self").get<bool>();
  c.link = j.at("link").get<std::string>();
  c.other = j.at("other").get<std::string>();
  c.depth_m = j.at("depth_m").get<double>();
  return c;
}

/// A worker's answer, as it crosses from the worker process to the writer (doubles exact).
nlohmann::json toJson(const Finished& f) {
  const PathMetrics& m = f.metrics;
  const DiversityResult& d = f.diversity;
  return {
      {"status", static_cast<int>(f.status)},
      {"time_s", f.time_s},
      {"outcome", static_cast<int>(f.output.outcome)},
      {"path", jointPathToJson(f.output.path)},
      {"candidates_checked", f.output.candidates_checked},
      {"configurations_checked", f.output.configurations_checked},
      {"screen_check_s", f.output.screen_check_s},
      {"screen_rejected", f.output.screen_rejected},
      {"details", f.output.details},
      {"measured", f.measured},
      {"first_contact", contactJson(m.first_contact)},
      {"metrics",
       {m.within_limits, m.collision_free, m.failure, m.goal_error.position_m,
        m.goal_error.angle_rad, m.reaches_goal, m.reaches_goal_strict, m.length_rad, m.smoothness,
        m.jerk, m.waypoints, number(m.min_clearance_m), number(m.min_self_clearance_m),
        m.max_step_rad, m.path_waypoints, number(m.goal_joint_distance_rad)}},
      {"diversity",
       {d.candidates, d.joint_rad.n, d.joint_rad.mean, d.joint_rad.std, d.ee_m.n, d.ee_m.mean,
        d.ee_m.std, d.goal_reaching, d.collision_free, d.both}}};
}

Finished finishedFromJson(const nlohmann::json& j) {
  Finished f;
  f.status = static_cast<TaskStatus>(j.at("status").get<int>());
  f.time_s = j.at("time_s").get<double>();
  f.output.outcome = static_cast<PlanOutcome>(j.at("outcome").get<int>());
  f.output.path = jointPathFromJson(j.at("path"));
  f.output.candidates_checked = j.at("candidates_checked").get<int>();
  f.output.configurations_checked = j.at("configurations_checked").get<int64_t>();
  f.output.screen_check_s = j.at("screen_check_s").get<double>();
  f.output.screen_rejected = j.at("screen_rejected").get<int>();
  f.output.details = j.at("details");
  f.measured = j.at("measured").get<bool>();
  f.metrics.first_contact = contactFromJson(j.value("first_contact", nlohmann::json()));
  const nlohmann::json& m = j.at("metrics");
  f.metrics.within_limits = m.at(0).get<bool>();
  f.metrics.collision_free = m.at(1).get<bool>();
  f.metrics.failure = m.at(2).get<std::string>();
  f.metrics.goal_error.position_m = m.at(3).get<double>();
  f.metrics.goal_error.angle_rad = m.at(4).get<double>();
  f.metrics.reaches_goal = m.at(5).get<bool>();
  f.metrics.reaches_goal_strict = m.at(6).get<bool>();
  f.metrics.length_rad = m.at(7).get<double>();
  f.metrics.smoothness = m.at(8).get<double>();
  f.metrics.jerk = m.at(9).get<double>();
  f.metrics.waypoints = m.at(10).get<int>();
  f.metrics.min_clearance_m = number(m.at(11));
  f.metrics.min_self_clearance_m = number(m.at(12));
  f.metrics.max_step_rad = m.at(13).get<double>();
  f.metrics.path_waypoints = m.at(14).get<int>();
  f.metrics.goal_joint_distance_rad = number(m.at(15));
  const nlohmann::json& d = j.at("diversity");
  f.diversity.candidates = d.at(0).get<int>();
  f.diversity.joint_rad = {d.at(1).get<int>(), d.at(2).get<double>(), d.at(3).get<double>()};
  f.diversity.ee_m = {d.at(4).get<int>(), d.at(5).get<double>(), d.at(6).get<double>()};
  f.diversity.goal_reaching = d.at(7).get<int>();
  f.diversity.collision_free = d.at(8).get<int>();
  f.diversity.both = d.at(9).get<int>();
  return f;
}

nlohmann::json metricsJson(const MetricSettings& m) {
  return {{"goal", {{"position_m", m.goal.position_m}, {"angle_rad", m.goal.angle_rad}}},
          {"strict_goal",
           {{"position_m", m.strict_goal.position_m}, {"angle_rad", m.strict_goal.angle_rad}}},
          {"max_step_rad", m.max_step_rad},
          {"resolution_rad", m.resolution_rad},
          {"clearance_cap_m", m.clearance_cap_m},
          {"limit_tolerance", m.limit_tolerance}};
}

std::string readCpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

/// The models row for the policy's metadata, inserted when no row has the same file hash.
int64_t ensureModelRow(db::Database& db, const nlohmann::json& meta, const std::string& path,
                       int64_t run_id) {
  const auto text = [&](const char* key) -> std::string {
    if (!meta.contains(key) || meta[key].is_null()) return "";
    return meta[key].is_string() ? meta[key].get<std::string>() : meta[key].dump();
  };
  const auto json = [&](const char* key, const char* alt) -> std::string {
    for (const char* k : {key, alt}) {
      if (meta.contains(k) && !meta[k].is_null())
        return meta[k].is_string() ? meta[k].get<std::string>() : meta[k].dump();
    }
    return "{}";
  };
  const std::string file_hash = text("file_hash");
  if (!file_hash.empty()) {
    db::Statement st = db.prepare("SELECT id FROM models WHERE file_hash = ?1 ORDER BY id LIMIT 1");
    st.bind(1, file_hash);
    if (st.step()) return st.columnInt64(0);
  }
  std::string name = text("name");
  if (name.empty()) name = std::filesystem::path(path).stem().string();
  std::string dataset_hash = text("dataset_hash");
  if (dataset_hash.empty()) dataset_hash = "unknown";
  db::ModelRow row{run_id,
                   name,
                   path,
                   std::nullopt,
                   json("config", "config_json"),
                   json("normalization", "normalization_json"),
                   json("stats", "stats_json"),
                   dataset_hash};
  if (!file_hash.empty()) row.file_hash = file_hash;
  return db::insertModel(db, row);
}

/// Task status from what the planner returned and what the path measures.
TaskStatus classify(const PlannerOutput& out, const PathMetrics* m) {
  if (out.outcome == PlanOutcome::Timeout) return TaskStatus::Timeout;
  if (out.outcome == PlanOutcome::NoPath || !m) return TaskStatus::NoPath;
  if (m->success()) return TaskStatus::Success;
  if (!m->within_limits || !m->collision_free) return TaskStatus::Collision;
  return TaskStatus::GoalMissed;
}

/// Verifies the suite in its own file and copies it into the results file unless it is there (or
/// is that file); returns its hash.
std::string copySuite(const std::string& suite_path, const std::string& suite_name,
                      const std::string& results_path) {
  std::string suite_hash;
  {
    db::Database suite_db = db::Database::open(suite_path, db::OpenMode::ReadOnly);
    const SuiteInfo s = findSuite(suite_db, suite_name);
    verifySuite(suite_db, s);
    suite_hash = s.hash;
  }
  const bool same_file = std::filesystem::exists(results_path) &&
                         std::filesystem::equivalent(results_path, suite_path);
  if (!same_file) {
    bool present = false;
    if (std::filesystem::exists(results_path)) {
      db::Database r = db::Database::open(results_path);
      db::Statement st = r.prepare("SELECT 1 FROM suites WHERE hash = ?1");
      st.bind(1, suite_hash);
      present = st.step();
    }
    if (!present) {
      const db::MergeReport m = db::mergeShards(results_path, {suite_path});
      if (m.shards_merged != 1) {
        throw Error(results_path + ": could not copy the suite from " + suite_path + ": " +
                    (m.skipped_reasons.empty() ? std::string("unknown reason")
                                               : m.skipped_reasons.front()));
      }
    }
  }
  return suite_hash;
}

/// The suite's tasks in suite order, each with its seed, and the scenes they use (refused when a
/// problem was made for another robot).
void loadTasks(db::Database& db, const SuiteInfo& suite, const RobotModel& robot, uint64_t seed,
               const std::string& results_path, std::vector<LoadedTask>& tasks,
               std::map<int64_t, SceneData>& scenes) {
  const std::string urdf_hash = contentHash(robot.urdfText());
  {
    db::Statement rh = db.prepare(
        "SELECT r.urdf_hash FROM problems p JOIN robots r ON r.id = p.robot_id WHERE p.id = ?1");
    for (const SuiteTask& st : suiteTasks(db, suite.id)) {
      rh.reset();
      rh.bind(1, st.problem_id);
      if (rh.step() && rh.columnText(0) != urdf_hash) {
        throw Error(results_path + ": suite problem " + std::to_string(st.problem_id) +
                    " was made for another robot (URDF hash " + rh.columnText(0) + "; " +
                    robot.source() + " has " + urdf_hash + ")");
      }
      const generator::Problem p = generator::loadProblem(db, st.problem_id);
      if (!scenes.count(p.scene_id)) {
        generator::Scene scene = generator::loadScene(db, p.scene_id);
        scenes[p.scene_id] = {std::move(scene.obstacles), std::move(scene.points)};
      }
      LoadedTask t;
      t.task.problem_id = st.problem_id;
      t.task.scene_id = p.scene_id;
      t.task.family = p.family;
      t.task.start = p.start;
      t.task.goal = p.goal;
      t.task.goal_pose = p.goal_pose;
      t.task.seed = deriveSeed(seed, {static_cast<uint64_t>(st.problem_id)});
      t.position = st.position;
      tasks.push_back(std::move(t));
    }
  }
  for (LoadedTask& t : tasks) t.task.scene_points = &scenes.at(t.task.scene_id).points;
}

/// The tasks of the diversity study: K of them, round-robin over families (suite order within
/// each), so K = 6 takes one task per family.
std::vector<size_t> diversityTasks(const std::vector<LoadedTask>& tasks, int k) {
  std::vector<size_t> diversity_tasks;
  if (k > 0) {
    std::map<std::string, std::vector<size_t>> by_family;
    std::vector<std::string> order;
    for (size_t i = 0; i < tasks.size(); ++i) {
      if (!by_family.count(tasks[i].task.family)) order.push_back(tasks[i].task.family);
      by_family[tasks[i].task.family].push_back(i);
    }
    for (size_t round = 0; diversity_tasks.size() < static_cast<size_t>(k); ++round) {
      bool any = false;
      for (const std::string& f : order) {
        if (round < by_family[f].size() && diversity_tasks.size() < static_cast<size_t>(k)) {
          diversity_tasks.push_back(by_family[f][round]);
          any = true;
        }
      }
      if (!any) break;
    }
  }
  return diversity_tasks;
}

/// The eval run of one planner (and study) on the suite: found by (suite, label, settings hash)
/// or created, with its pending tasks (those without a final row); its report entry goes into
/// `report`.
EvalRun openEvalRun(db::Database& db, const SuiteInfo& suite, const PlannerSpec& spec,
                    bool diversity, const EvalSettings& settings, const nlohmann::json& model_json,
                    std::optional<int64_t> model_id, int64_t run_id,
                    const std::vector<int64_t>& problem_ids,
                    const std::vector<size_t>& diversity_tasks, EvalReport& report) {
  const size_t task_count = problem_ids.size();
  EvalRun run;
  run.spec = spec;
  run.diversity = diversity;
  run.label = spec.label();
  nlohmann::json js = plannerSettingsJson(spec, settings.planner);
  js["suite_hash"] = suite.hash;
  js["seed"] = settings.seed;
  js["metrics"] = metricsJson(settings.metrics);
  js["study"] = diversity ? "diversity" : "table";
  if (!diversity) js["task_timeout_s"] = settings.task_timeout_s;
  // The model enters the identity by its file hash's digits (see hashDigits), so an eval run
  // started before hashes carried their prefix resumes.
  if (spec.isPolicy())
    js["model"] = model_json.is_object()
                      ? nlohmann::json{{"file_hash",
                                        hashDigits(model_json.value("file_hash", std::string()))}}
                      : nlohmann::json(nullptr);
  const std::string config_hash = contentHash(js.dump());
  js["config_hash"] = config_hash;
  if (spec.isPolicy()) js["model"] = model_json;
  {
    db::Statement find = db.prepare(
        "SELECT id FROM eval_runs WHERE suite_id = ?1 AND planner = ?2 AND config_hash = ?3");
    find.bind(1, suite.id);
    find.bind(2, run.label);
    find.bind(3, config_hash);
    if (find.step()) {
      run.id = find.columnInt64(0);
    } else {
      db::Transaction tx(db);
      db::Statement ins = db.prepare(
          "INSERT INTO eval_runs (run_id, suite_hash, planner, model_id, settings_json, "
          "started_at, suite_id, config_hash) "
          "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
      ins.bind(1, run_id);
      ins.bind(2, suite.hash);
      ins.bind(3, run.label);
      if (spec.isPolicy()) {
        ins.bind(4, model_id);
      } else {
        ins.bindNull(4);
      }
      ins.bind(5, js.dump());
      ins.bind(6, db::utcNow());
      ins.bind(7, suite.id);
      ins.bind(8, config_hash);
      ins.run();
      run.id = db.lastInsertId();
      tx.commit();
    }
  }
  std::set<int64_t> done;
  {
    // An error row is final after error_attempts failures (or never, with retry_errors);
    // before that its task is pending again and the new row replaces it.
    db::Statement st = db.prepare(
        diversity ? "SELECT problem_id, 'done', 0 FROM diversity_results WHERE eval_run_id = ?1"
                  : "SELECT problem_id, status, coalesce(json_extract(details_json, "
                    "'$.error_attempts'), 1) "
                    "FROM eval_results WHERE eval_run_id = ?1");
    st.bind(1, run.id);
    while (st.step()) {
      const int64_t problem = st.columnInt64(0);
      const int attempts = static_cast<int>(st.columnInt64(2));
      if (st.columnText(1) == "error" &&
          (settings.retry_errors || attempts < settings.error_attempts)) {
        run.retried[problem] = attempts;
      } else {
        done.insert(problem);
      }
    }
  }
  const std::vector<size_t> candidates_idx = [&] {
    if (diversity) return diversity_tasks;
    std::vector<size_t> all(task_count);
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    return all;
  }();
  for (size_t i : candidates_idx) {
    if (done.count(problem_ids[i])) continue;
    if (settings.limit > 0 && static_cast<int>(run.pending.size()) >= settings.limit) break;
    run.pending.push_back(i);
  }
  PlannerRunReport pr;
  pr.label = run.label;
  pr.diversity = diversity;
  pr.eval_run_id = run.id;
  pr.tasks = static_cast<int>(candidates_idx.size());
  pr.pending = static_cast<int>(run.pending.size());
  for (size_t i : run.pending) pr.retried += run.retried.count(problem_ids[i]) ? 1 : 0;
  report.runs.push_back(pr);
  return run;
}

/// Writes one finished task's row (diversity_results or eval_results, and its stored path),
/// replacing the task's earlier error row; inside the caller's transaction.
void writeResult(db::Database& db, const Finished& f, const EvalRun& run, const LoadedTask& lt,
                 int64_t run_id, const std::string& config_hash, bool store_paths,
                 Eigen::Index dof) {
  nlohmann::json details = f.output.details;
  details["position"] = lt.position;
  details["family"] = lt.task.family;
  details["seed"] = static_cast<int64_t>(lt.task.seed & 0x7FFFFFFFFFFFFFFFULL);
  if (!f.error.empty()) details["error"] = f.error;
  const auto earlier = run.retried.find(lt.task.problem_id);
  if (f.status == TaskStatus::Error)
    details["error_attempts"] = (earlier != run.retried.end() ? earlier->second : 0) + 1;
  if (earlier != run.retried.end()) {
    // The earlier error row is replaced by this attempt's, in the same transaction.
    db::Statement del = db.prepare(
        "DELETE FROM eval_results WHERE eval_run_id = ?1 AND problem_id = ?2 AND status = "
        "'error'");
    del.bind(1, run.id);
    del.bind(2, lt.task.problem_id);
    del.run();
  }
  if (run.diversity) {
    db::DiversityResultRow row;
    row.eval_run_id = run.id;
    row.problem_id = lt.task.problem_id;
    row.run_id = run_id;
    row.candidates = std::max(1, f.diversity.candidates);
    if (f.status == TaskStatus::Success) {
      row.joint_diversity_rad = f.diversity.joint_rad.mean;
      row.joint_diversity_std = f.diversity.joint_rad.std;
      row.ee_diversity_m = f.diversity.ee_m.mean;
      row.ee_diversity_std = f.diversity.ee_m.std;
    }
    row.goal_reaching = f.diversity.goal_reaching;
    row.collision_free = f.diversity.collision_free;
    row.both_ok = f.diversity.both;
    row.time_s = f.time_s;
    row.details_json = details.dump();
    db::insertDiversityResult(db, row);
  } else {
    std::optional<int64_t> trajectory_id;
    if (f.measured) {
      details["goal_error_m"] = f.metrics.goal_error.position_m;
      details["goal_error_deg"] = f.metrics.goal_error.angle_rad / kDegree;
      details["waypoints"] = f.metrics.waypoints;
      if (!f.metrics.failure.empty()) details["failure"] = f.metrics.failure;
      if (f.metrics.first_contact.found)
        details["first_contact"] = contactJson(f.metrics.first_contact);
      if (store_paths) {
        const JointPath& path = f.output.path;
        Eigen::MatrixXd w(static_cast<Eigen::Index>(path.size()), dof);
        for (size_t t = 0; t < path.size(); ++t)
          w.row(static_cast<Eigen::Index>(t)) = path[t].transpose();
        db::TrajectoryRow row;
        row.run_id = run_id;
        row.problem_id = lt.task.problem_id;
        row.planner = run.label;
        row.status = taskStatusName(f.status);
        row.waypoints = w;
        row.time_s = f.time_s;
        row.length_rad = f.metrics.length_rad;
        row.smoothness = f.metrics.smoothness;
        row.jerk = f.metrics.jerk;
        row.solver_stats_json = nlohmann::json{{"eval_run_id", run.id}}.dump();
        row.seed = static_cast<int64_t>(lt.task.seed & 0x7FFFFFFFFFFFFFFFULL);
        row.config_hash = config_hash;
        trajectory_id = db::insertTrajectory(db, row);
      }
    }
    db::EvalResultRow row;
    row.eval_run_id = run.id;
    row.problem_id = lt.task.problem_id;
    row.trajectory_id = trajectory_id;
    row.status = taskStatusName(f.status);
    row.time_s = f.time_s;
    row.success_5cm = f.status == TaskStatus::Success;
    row.success_1cm = row.success_5cm && f.metrics.successStrict();
    auto finite = [](double v) {
      return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
    };
    if (f.measured) {
      row.length_rad = f.metrics.length_rad;
      row.smoothness = f.metrics.smoothness;
      row.jerk = f.metrics.jerk;
      row.min_clearance_m = finite(f.metrics.min_clearance_m);
      row.min_self_clearance_m = finite(f.metrics.min_self_clearance_m);
      row.max_step_rad = f.metrics.max_step_rad;
      row.waypoints = f.metrics.path_waypoints;
      row.goal_distance_rad = finite(f.metrics.goal_joint_distance_rad);
    }
    row.candidates_checked = f.output.candidates_checked;
    row.details_json = details.dump();
    row.run_id = run_id;
    db::insertEvalResult(db, row);
  }
}

}  // namespace

nlohmann::json machineInfo() {
  struct utsname u {};
  std::string os = "unknown";
  if (uname(&u) == 0) os = std::string(u.sysname) + " " + u.release + " " + u.machine;
  return {{"host", db::hostName()},
          {"cpu", readCpuModel()},
          {"hardware_threads", std::thread::hardware_concurrency()},
          {"os", os}};
}

double taskDeadline(double task_timeout_s) {
  return task_timeout_s + std::max(1.0, 0.1 * task_timeout_s);
}

int torchThreadsFor(int requested, int hardware_threads, int workers) {
  return requested > 0 ? requested
                       : std::max(1, std::max(1, hardware_threads) / std::max(1, workers));
}

EvalReport runEvaluation(const EvalSettings& settings_in, const RobotModel& robot,
                         const PlannerFactory& factory, const EvalProgress& progress) {
  EvalSettings settings = settings_in;
  if (settings.workers < 1)
    throw Error("--workers must be >= 1, got " + std::to_string(settings.workers));
  if (settings.planners.empty()) throw Error("fmp eval: no --planner given");
  const std::string results_path =
      settings.results_path.empty() ? settings.suite_path : settings.results_path;
  EvalReport report;
  report.results_path = results_path;

  // 1. The suite, verified where it was made, then copied into the results file (once).
  const std::string suite_hash = copySuite(settings.suite_path, settings.suite, results_path);
  db::Database db = db::Database::open(results_path);
  const SuiteInfo suite = findSuite(db, suite_hash);
  verifySuite(db, suite);
  report.suite_hash = suite.hash;

  // 2. Tasks and scenes.
  std::vector<LoadedTask> tasks;
  std::map<int64_t, SceneData> scenes;
  loadTasks(db, suite, robot, settings.seed, results_path, tasks, scenes);
  report.suite_tasks = static_cast<int>(tasks.size());

  // 3. The model (loaded here once to record it; each worker loads its own copy).
  bool any_policy = false, any_ompl = false;
  for (const PlannerSpec& p : settings.planners) {
    any_policy = any_policy || p.isPolicy();
    any_ompl = any_ompl || !p.isPolicy();
  }
  if (any_policy && settings.isolation == WorkerIsolation::Processes &&
      settings.planner.device != "cpu") {
    // A CUDA context does not survive fork: the policy's device is shared by threads instead.
    spdlog::info("--device {}: workers run as threads of one process (CUDA does not survive fork)",
                 settings.planner.device);
    settings.isolation = WorkerIsolation::Threads;
  }
  nlohmann::json machine = machineInfo();
  const int torch_threads =
      torchThreadsFor(settings.torch_threads, static_cast<int>(std::thread::hardware_concurrency()),
                      settings.workers);
  // The thread count is recorded: OpenBLAS sums in another order with another count, so fmp view
  // needs it to draw a policy run's candidates again bit for bit.
  nlohmann::json run_settings{{"suite_hash", suite.hash},
                              {"suite", suite.name},
                              {"workers", settings.workers},
                              {"torch_threads", torch_threads},
                              {"isolation", workerIsolationName(settings.isolation)},
                              {"seed", settings.seed},
                              {"machine", machine},
                              {"metrics", metricsJson(settings.metrics)}};
  nlohmann::json planners_json = nlohmann::json::array();
  for (const PlannerSpec& p : settings.planners) planners_json.push_back(p.label());
  run_settings["planners"] = planners_json;
  const int64_t run_id =
      db::beginRun(db, {"eval", static_cast<int64_t>(settings.seed & 0x7FFFFFFFFFFFFFFFULL),
                        run_settings.dump(), settings.note});
  report.run_id = run_id;

  std::unique_ptr<policy::FlowPolicy> main_policy;
  std::optional<int64_t> model_id;
  nlohmann::json model_json = nullptr;
  const bool processes = settings.isolation == WorkerIsolation::Processes;
  // Worker processes are forked from this one, and thread pools do not survive fork: this
  // process loads the model with one thread (no pool started) and each worker sets its own count.
  if (any_policy) policy::setTorchThreads(processes ? 1 : torch_threads);
  try {
    if (any_policy && !settings.planner.model_path.empty()) {
      main_policy =
          policy::FlowPolicy::load(settings.planner.model_path, robot, settings.planner.device);
      const nlohmann::json& meta = main_policy->metadata();
      for (const PlannerSpec& p : settings.planners)
        checkModelHead(p, main_policy->head(), settings.planner.model_path);
      {
        db::Transaction tx(db);
        model_id = ensureModelRow(db, meta, settings.planner.model_path, run_id);
        tx.commit();
      }
      model_json = {{"path", settings.planner.model_path},
                    {"file_hash", meta.value("file_hash", std::string())},
                    {"name", meta.value("name", std::string())},
                    {"max_step_rad", main_policy->maxStepRad()},
                    {"rollout_steps", main_policy->rolloutSteps()},
                    {"chunk_size", main_policy->chunkSize()},
                    {"head", main_policy->head()},
                    {"head_arch", meta.at("config").value("head_arch", std::string("mlp"))}};
      if (settings.metrics.max_step_rad <= 0 && main_policy->maxStepRad() > 0)
        settings.metrics.max_step_rad = main_policy->maxStepRad();
    } else if (any_policy) {
      model_json = {{"path", settings.planner.model_path}};
    }
  } catch (...) {
    db::endRun(db, run_id, "failed");
    throw;
  }
  if (settings.metrics.max_step_rad <= 0) settings.metrics.max_step_rad = kDefaultMaxStepRad;
  settings.planner.max_step_rad = settings.metrics.max_step_rad;
  // Planners check motions at the judge's segment step: a path they call free is judged free.
  settings.planner.motion_resolution_rad = settings.metrics.resolution_rad;
  if (any_ompl) expert::seedOmpl(settings.seed);

  // 4. Eval runs: found by (suite, label, settings hash) or created; pending tasks for each.
  std::vector<EvalRun> runs;
  const std::vector<size_t> diversity_tasks = diversityTasks(tasks, settings.diversity_queries);
  std::vector<int64_t> problem_ids;
  for (const LoadedTask& t : tasks) problem_ids.push_back(t.task.problem_id);
  for (const PlannerSpec& spec : settings.planners) {
    for (int study = 0; study < 2; ++study) {
      const bool diversity = study == 1;
      if (diversity && (settings.diversity_queries <= 0 || !spec.isPolicy() || spec.candidates < 2))
        continue;  // pairs need N >= 2
      if (!diversity && settings.diversity_only) continue;
      runs.push_back(openEvalRun(db, suite, spec, diversity, settings, model_json, model_id, run_id,
                                 problem_ids, diversity_tasks, report));
    }
  }
  std::vector<Job> jobs;
  for (size_t r = 0; r < runs.size(); ++r) {
    for (size_t t : runs[r].pending) jobs.push_back({r, t});
  }

  // 5. Workers plan (in their own processes by default); this process writes.
  const auto t0 = std::chrono::steady_clock::now();
  CollisionWorld prototype(robot);
  // The sphere model is fitted (or read) once when a run uses it; workers clone it.
  bool any_spheres = false;
  for (const EvalRun& run : runs)
    any_spheres = any_spheres || run.spec.checker == CheckerKind::Spheres;
  std::unique_ptr<CollisionChecker> sphere_prototype;
  if (any_spheres) sphere_prototype = makeChecker(CheckerKind::Spheres, robot);
  const WorkerFactory make_worker = [&](int worker) -> JobFunction {
    if (processes && any_policy) policy::setTorchThreads(torch_threads);
    // One worker's state, kept across its tasks: worlds, the loaded scene, planners by eval run.
    struct State {
      std::unique_ptr<CollisionWorld> world;
      std::unique_ptr<CollisionChecker> spheres;
      WorkerResources resources;
      int64_t loaded_scene{-1};
      std::map<size_t, std::unique_ptr<Planner>> planners;
    };
    auto state = std::make_shared<State>();
    state->world = prototype.clone();
    if (sphere_prototype) state->spheres = sphere_prototype->cloneChecker();
    state->resources.robot = &robot;
    // A worker process has its own copy of the loaded model; threads share it with worker 0 only.
    if (processes || worker == 0) state->resources.policy = std::move(main_policy);
    return [&, state](size_t i) {
      const Job job = jobs[i];
      const EvalRun& run = runs[job.run];
      const Task& task = tasks[job.task].task;
      CollisionWorld& world = *state->world;
      Finished f;  // its job is the writer's to set: it does not cross to the writer
      if (task.scene_id != state->loaded_scene) {
        world.setObstacles(scenes.at(task.scene_id).obstacles);
        if (state->spheres) state->spheres->setObstacles(scenes.at(task.scene_id).obstacles);
        state->loaded_scene = task.scene_id;
      }
      std::unique_ptr<Planner>& planner = state->planners[job.run];
      if (!planner) planner = factory(run.spec, settings.planner, state->resources);
      const auto start = std::chrono::steady_clock::now();
      if (run.diversity) {
        double sample_s = 0;
        const std::vector<JointPath> candidates = planner->sampleCandidates(task, sample_s);
        f.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        f.diversity =
            measureDiversity(world, candidates, task.goal_pose, settings.planner.best_of_n);
        f.output.details["sample_s"] = sample_s;
        f.status = TaskStatus::Success;
      } else {
        CollisionChecker& screen = run.spec.checker == CheckerKind::Spheres
                                       ? *state->spheres
                                       : static_cast<CollisionChecker&>(world);
        TaskWorld task_world{world, screen};
        Task timed = task;
        timed.deadline = Deadline::after(settings.task_timeout_s, start);
        f.output = planner->plan(timed, task_world);
        f.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() -
                   f.output.screen_check_s;
        if (f.output.outcome == PlanOutcome::Path && !f.output.path.empty()) {
          f.metrics =
              measurePath(world, f.output.path, task.goal_pose, settings.metrics, &task.goal);
          f.measured = true;
        }
        f.status = classify(f.output, f.measured ? &f.metrics : nullptr);
        if (f.time_s > settings.task_timeout_s) f.status = TaskStatus::Timeout;
      }
      return toJson(f);
    };
  };
  JobRunnerOptions options;
  options.workers = settings.workers;
  options.isolation = settings.isolation;
  options.hard_deadline_s = settings.hard_deadline_s > 0 ? settings.hard_deadline_s
                                                         : taskDeadline(settings.task_timeout_s);

  std::map<size_t, std::string> config_hashes;
  for (size_t r = 0; r < runs.size(); ++r) {
    db::Statement st = db.prepare("SELECT config_hash FROM eval_runs WHERE id = ?1");
    st.bind(1, runs[r].id);
    if (st.step()) config_hashes[r] = st.columnText(0);
  }
  int done = 0, successes = 0;
  const JobWriter write = [&](size_t i, JobOutcome&& outcome) {
    Finished f;
    if (!outcome.ok && !outcome.deadline && settings.stop_on_error) throw Error(outcome.failure);
    if (outcome.ok) {
      f = finishedFromJson(outcome.result);
    } else {
      // The planner threw, or its worker process crashed: an error row, and on. Stopped at the
      // deadline: a timeout, at the time it was stopped.
      f.status = outcome.deadline ? TaskStatus::Timeout : TaskStatus::Error;
      f.error = outcome.failure;
      if (outcome.deadline) f.time_s = options.hard_deadline_s;
    }
    f.job = jobs[i];
    const EvalRun& run = runs[f.job.run];
    const LoadedTask& lt = tasks[f.job.task];
    db::Transaction tx(db);
    writeResult(db, f, run, lt, run_id, config_hashes[f.job.run], settings.store_paths,
                robot.dof());
    tx.commit();
    ++done;
    if (f.status == TaskStatus::Success) ++successes;
    for (PlannerRunReport& pr : report.runs) {
      if (pr.eval_run_id == run.id && pr.diversity == run.diversity) {
        ++pr.processed;
        ++pr.by_status[taskStatusName(f.status)];
        pr.screen_rejected += f.output.screen_rejected;
      }
    }
    if (progress) progress({done, static_cast<int>(jobs.size()), successes, run.label});
  };
  try {
    runJobs(jobs.size(), options, make_worker, write);
  } catch (const Interrupted&) {
    db::endRun(db, run_id, "interrupted");
    throw;
  } catch (...) {
    // The runner has stopped and joined the workers.
    db::endRun(db, run_id, "failed");
    throw;
  }
  // An eval run is complete when every task (or diversity query) has a row.
  for (size_t r = 0; r < runs.size(); ++r) {
    db::Statement count = db.prepare(
        runs[r].diversity ? "SELECT count(*) FROM diversity_results WHERE eval_run_id = ?1"
                          : "SELECT count(*) FROM eval_results WHERE eval_run_id = ?1");
    count.bind(1, runs[r].id);
    count.step();
    const int64_t rows = count.columnInt64(0);
    if (rows >= report.runs[r].tasks) {
      db::Statement end =
          db.prepare("UPDATE eval_runs SET ended_at = ?2 WHERE id = ?1 AND ended_at IS NULL");
      end.bind(1, runs[r].id);
      end.bind(2, db::utcNow());
      end.run();
    }
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  db::endRun(db, run_id, "done");
  return report;
}

}  // namespace fmp::evaluator
