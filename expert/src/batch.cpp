// The expert batch runner: a pending-problem query, worker threads, a single SQLite writer.
#include "fmp/expert/batch.h"

#include <dlfcn.h>

#include <chrono>
#include <memory>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/job_runner.h"
#include "fmp/core/rng.h"
#include "fmp/core/shutdown.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"
#include "fmp/db/provenance.h"
#include "fmp/db/rows.h"
#include "fmp/generator/scene_store.h"

namespace fmp::expert {
namespace {

struct PendingProblem {
  int64_t id;
  int64_t scene_id;
  Eigen::VectorXd start, goal;
};

uint64_t problemSeed(uint64_t run_seed, int64_t problem_id) {
  return deriveSeed(run_seed, {static_cast<uint64_t>(problem_id)});
}

/// A worker's answer, as it crosses from the worker process to the writer (doubles exact).
nlohmann::json resultToJson(const ExpertResult& r) {
  return {{"status", static_cast<int>(r.status)},
          {"detail", r.detail},
          {"path", jointPathToJson(r.path)},
          {"seed_raw", jointPathToJson(r.seed_raw)},
          {"seed_simplified", jointPathToJson(r.seed_simplified)},
          {"attempts", r.attempts},
          {"ipopt_iterations", r.ipopt_iterations},
          {"optimizer_evaluations", r.optimizer_evaluations},
          {"optimizer_configurations", r.optimizer_configurations},
          {"waypoints", r.waypoints},
          {"plan_s", r.plan_s},
          {"simplify_s", r.simplify_s},
          {"optimize_s", r.optimize_s},
          {"verify_s", r.verify_s},
          {"total_s", r.total_s},
          {"min_clearance_m", r.min_clearance_m},
          {"screen_rejected", r.screen_rejected},
          {"source", r.source}};
}

ExpertResult resultFromJson(const nlohmann::json& j) {
  ExpertResult r;
  r.status = static_cast<ExpertStatus>(j.at("status").get<int>());
  r.detail = j.at("detail").get<std::string>();
  r.path = jointPathFromJson(j.at("path"));
  r.seed_raw = jointPathFromJson(j.at("seed_raw"));
  r.seed_simplified = jointPathFromJson(j.at("seed_simplified"));
  r.attempts = j.at("attempts").get<int>();
  r.ipopt_iterations = j.at("ipopt_iterations").get<int>();
  r.optimizer_evaluations = j.at("optimizer_evaluations").get<int>();
  r.optimizer_configurations = j.at("optimizer_configurations").get<int64_t>();
  r.waypoints = j.at("waypoints").get<int>();
  r.plan_s = j.at("plan_s").get<double>();
  r.simplify_s = j.at("simplify_s").get<double>();
  r.optimize_s = j.at("optimize_s").get<double>();
  r.verify_s = j.at("verify_s").get<double>();
  r.total_s = j.at("total_s").get<double>();
  r.min_clearance_m = j.at("min_clearance_m").get<double>();
  r.screen_rejected = j.at("screen_rejected").get<int>();
  r.source = j.at("source").get<std::string>();
  return r;
}

/// Ipopt's MUMPS calls BLAS; with several workers, OpenBLAS's own threads would oversubscribe
/// the cores, so keep it single-threaded when it is the BLAS in use.
void singleThreadedBlas() {
  using SetThreads = void (*)(int);
  if (auto* f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(1);
}

/// Metrics of a planner path on the dataset's step scale (interpolated to the per-step bound),
/// so they compare with the expert's (ARCHITECTURE.md: classical paths are interpolated first).
nlohmann::json pathStats(const JointPath& raw, double max_step) {
  if (raw.empty()) return nullptr;
  const JointPath p = interpolateToMaxStep(raw, max_step);
  return {{"vertices", raw.size()},
          {"waypoints", p.size()},
          {"length_rad", pathLength(p)},
          {"smoothness", pathSmoothness(p)},
          {"jerk", pathJerk(p)}};
}

}  // namespace

double BatchSettings::hardDeadline() const {
  return hardDeadlineOrDefault(hard_deadline_s, expert.problem_timeout_s);
}

BatchReport runExpertBatch(const BatchSettings& settings, const RobotModel& robot,
                           const BatchProgress& progress) {
  if (settings.workers < 1)
    throw Error("--workers must be >= 1, got " + std::to_string(settings.workers));
  singleThreadedBlas();
  seedOmpl(settings.expert.run_seed);
  db::Database db = db::Database::open(settings.db_path);
  const std::string config_hash = settings.expert.configHash();
  const std::string urdf_hash = contentHash(robot.urdfText());

  // Pending problems, grouped by scene so each scene's obstacles are loaded once.
  std::vector<PendingProblem> pending;
  {
    db::Statement st = db.prepare(
        "SELECT p.id, p.scene_id, p.start, p.start_shape, p.goal, p.goal_shape, r.urdf_hash FROM "
        "problems p "
        "JOIN robots r ON r.id = p.robot_id WHERE NOT EXISTS (SELECT 1 FROM trajectories t WHERE "
        "t.problem_id = p.id AND t.planner = 'expert' AND t.config_hash = ?1) ORDER BY p.scene_id, "
        "p.id");
    st.bind(1, config_hash);
    while (st.step()) {
      if (st.columnText(6) != urdf_hash) {
        throw Error(settings.db_path + ": problem " + std::to_string(st.columnInt64(0)) +
                    " was made for another robot URDF (hash " + st.columnText(6) + ", loaded " +
                    robot.source() + " has " + urdf_hash + ")");
      }
      pending.push_back({st.columnInt64(0), st.columnInt64(1),
                         db::decodeF64Vector(st.columnBlob(2), st.columnText(3), "problems.start"),
                         db::decodeF64Vector(st.columnBlob(4), st.columnText(5), "problems.goal")});
      if (settings.limit > 0 && static_cast<int>(pending.size()) >= settings.limit) break;
    }
  }
  BatchReport report;
  report.pending = static_cast<int>(pending.size());
  nlohmann::json run_settings = settings.expert.toJson();
  run_settings["workers"] = settings.workers;
  run_settings["limit"] = settings.limit;
  run_settings["isolation"] = workerIsolationName(settings.isolation);
  run_settings["hard_deadline_s"] = settings.hardDeadline();
  run_settings["config_hash"] = config_hash;
  run_settings["robot"] = robot.name();
  report.run_id = db::beginRun(
      db, {"expert", static_cast<int64_t>(settings.expert.run_seed & 0x7FFFFFFFFFFFFFFFULL),
           run_settings.dump(), ""});

  std::map<int64_t, std::vector<Obstacle>> scenes;
  for (const PendingProblem& p : pending) {
    if (!scenes.count(p.scene_id))
      scenes[p.scene_id] = generator::loadScene(db, p.scene_id).obstacles;
  }

  // Workers solve; this process writes. Each worker builds its own worlds (in its own process
  // by default, so Ipopt's MUMPS runs in parallel and a crash costs one problem).
  const auto t0 = std::chrono::steady_clock::now();
  CollisionWorld prototype(robot);
  // The sphere model is fitted (or read) once; workers clone it.
  std::unique_ptr<CollisionChecker> screen_prototype;
  if (settings.expert.checker != CheckerKind::Bullet)
    screen_prototype = makeChecker(settings.expert.checker, robot);
  const WorkerFactory make_worker = [&](int) -> JobFunction {
    std::shared_ptr<CollisionWorld> world = prototype.clone();
    std::shared_ptr<CollisionChecker> screen =
        screen_prototype ? screen_prototype->cloneChecker() : nullptr;
    auto loaded_scene = std::make_shared<int64_t>(-1);
    return [&, world, screen, loaded_scene](size_t i) {
      const PendingProblem& p = pending[i];
      if (p.scene_id != *loaded_scene) {
        world->setObstacles(scenes.at(p.scene_id));
        if (screen) screen->setObstacles(scenes.at(p.scene_id));
        *loaded_scene = p.scene_id;
      }
      const uint64_t seed = problemSeed(settings.expert.run_seed, p.id);
      return resultToJson(screen
                              ? solveExpert(*world, *screen, p.start, p.goal, settings.expert, seed)
                              : solveExpert(*world, p.start, p.goal, settings.expert, seed));
    };
  };
  JobRunnerOptions options;
  options.workers = settings.workers;
  options.isolation = settings.isolation;
  options.hard_deadline_s = settings.hardDeadline();

  int successes = 0;
  const JobWriter write = [&](size_t i, JobOutcome&& outcome) {
    const PendingProblem& p = pending[i];
    const uint64_t seed = problemSeed(settings.expert.run_seed, p.id);
    ExpertResult r;
    if (outcome.ok) {
      r = resultFromJson(outcome.result);
    } else {
      // The solver threw, or its worker process crashed or was killed: an error row, and on.
      r.status = ExpertStatus::Error;
      r.detail = outcome.failure;
    }
    nlohmann::json stats{
        {"detail", r.detail},
        {"attempts", r.attempts},
        {"ipopt_iterations", r.ipopt_iterations},
        {"optimizer_evaluations", r.optimizer_evaluations},
        {"optimizer_configurations", r.optimizer_configurations},
        {"waypoints", r.waypoints},
        {"plan_s", r.plan_s},
        {"simplify_s", r.simplify_s},
        {"optimize_s", r.optimize_s},
        {"verify_s", r.verify_s},
        {"min_clearance_m", r.min_clearance_m},
        {"seed_raw", pathStats(r.seed_raw, settings.expert.optimizer.max_step_rad)},
        {"seed_simplified", pathStats(r.seed_simplified, settings.expert.optimizer.max_step_rad)},
        {"straight_line_rad", (p.goal - p.start).norm()},
        {"checker", checkerKindName(settings.expert.checker)},
        {"screen_rejected", r.screen_rejected},
        {"source", r.source}};
    db::TrajectoryRow row;
    row.run_id = report.run_id;
    row.problem_id = p.id;
    row.planner = "expert";
    row.status = expertStatusName(r.status);
    if (r.status == ExpertStatus::Success) {
      Eigen::MatrixXd w(static_cast<Eigen::Index>(r.path.size()), robot.dof());
      for (size_t t = 0; t < r.path.size(); ++t)
        w.row(static_cast<Eigen::Index>(t)) = r.path[t].transpose();
      row.waypoints = w;
      row.length_rad = pathLength(r.path);
      row.smoothness = pathSmoothness(r.path);
      row.jerk = pathJerk(r.path);
      ++successes;
    }
    row.time_s = r.total_s;
    row.solver_stats_json = stats.dump();
    row.seed = static_cast<int64_t>(seed & 0x7FFFFFFFFFFFFFFFULL);
    row.config_hash = config_hash;
    row.attempts = r.attempts;
    db::Transaction tx(db);
    db::insertTrajectory(db, row);
    tx.commit();
    ++report.processed;
    ++report.by_status[expertStatusName(r.status)];
    if (!r.source.empty()) ++report.by_source[r.source];
    report.plan_s += r.plan_s;
    report.simplify_s += r.simplify_s;
    report.optimize_s += r.optimize_s;
    report.verify_s += r.verify_s;
    report.screen_rejected += r.screen_rejected;
    if (progress) progress(report.processed, report.pending, successes);
  };
  try {
    runJobs(pending.size(), options, make_worker, write);
  } catch (const Interrupted&) {
    db::endRun(db, report.run_id, "interrupted");
    throw;
  } catch (...) {
    // A failing write (disk full, a locked or corrupt shard): the runner has stopped and joined
    // the workers; mark the run failed and report the error.
    db::endRun(db, report.run_id, "failed");
    throw;
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  db::endRun(db, report.run_id, "done");
  return report;
}

}  // namespace fmp::expert
