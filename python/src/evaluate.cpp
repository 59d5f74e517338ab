// fmp._fmp.evaluate: a Python policy's candidates through fmp eval's best-of-N, judge and rows.
#include "fmp/evaluator/evaluate.h"

#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "bindings.h"
#include "fmp/core/error.h"
#include "fmp/core/shutdown.h"
#include "fmp/db/database.h"
#include "fmp/evaluator/external_planner.h"
#include "fmp/evaluator/suite.h"
#include "fmp/generator/scene_store.h"

namespace fmp::python {
namespace {

/// What the policy calls share. Its Python objects are only touched with the GIL held, and are
/// released by evaluate() (which holds it), never by a worker thread.
struct PolicyCall {
  py::object policy;
  py::object robot;  ///< the fmp.Robot handed to the policy in every task
  int candidates{1};
  int dof{0};
  bool keep_failure{true};  ///< on_error "raise": the run stops at the first exception
  std::mutex mutex;
  std::exception_ptr failure;    ///< the policy's first exception, raised again by evaluate()
  std::exception_ptr interrupt;  ///< KeyboardInterrupt (or a signal handler's exception)
};

py::array_t<double> vectorArray(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

/// The task as the policy gets it: a dict of numpy arrays and numbers.
py::dict taskDict(const evaluator::Task& task, const PolicyCall& call) {
  py::dict d;
  d["problem_id"] = task.problem_id;
  d["scene_id"] = task.scene_id;
  d["family"] = task.family;
  const size_t p = task.scene_points ? task.scene_points->size() : 0;
  py::array_t<float> points({static_cast<py::ssize_t>(p), py::ssize_t{3}});
  float* data = points.mutable_data();
  for (size_t i = 0; i < p; ++i)
    for (int k = 0; k < 3; ++k) data[3 * i + static_cast<size_t>(k)] = (*task.scene_points)[i][k];
  d["points"] = points;
  d["start"] = vectorArray(task.start);
  d["goal"] = vectorArray(task.goal);
  d["goal_pose"] = poseArray(task.goal_pose);
  d["seed"] = task.seed;
  d["n"] = call.candidates;
  d["dof"] = call.dof;
  d["robot"] = call.robot;
  d["time_left_s"] = task.deadline.remainingS();
  return d;
}

/// One [K, dof] path of `value` (a candidate of a list) as waypoints.
JointPath pathFrom(const py::handle& value, int dof, size_t index) {
  const auto array = DoubleArray::ensure(value);
  if (!array) {
    throw Error("the policy's candidate " + std::to_string(index) + " is a " +
                std::string(py::str(value.get_type().attr("__name__"))) +
                ", expected an array [K, " + std::to_string(dof) + "]");
  }
  if (array.ndim() != 2 || array.shape(1) != dof) {
    throw Error("the policy's candidate " + std::to_string(index) + " has shape " +
                shapeText(array) + ", expected [K, " + std::to_string(dof) + "] (K waypoints)");
  }
  JointPath path;
  const double* data = array.data();
  for (py::ssize_t t = 0; t < array.shape(0); ++t)
    path.emplace_back(Eigen::Map<const Eigen::VectorXd>(data + t * dof, dof));
  return path;
}

/// The policy's answer as candidate paths: an array [N, K, dof], or a list of [K_i, dof] arrays
/// (paths of different lengths). Throws fmp::Error naming the shape otherwise.
std::vector<JointPath> candidatesFrom(const py::object& value, const PolicyCall& call) {
  const int dof = call.dof;
  const std::string expected = "expected [N, K, " + std::to_string(dof) +
                               "] (N candidate paths of K waypoints; one path is [1, K, " +
                               std::to_string(dof) + "]) or a list of [K, " + std::to_string(dof) +
                               "] arrays";
  std::vector<JointPath> out;
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    const py::sequence items = value.cast<py::sequence>();
    for (size_t i = 0; i < items.size(); ++i) out.push_back(pathFrom(items[i], dof, i));
  } else {
    const auto array = DoubleArray::ensure(value);
    if (!array) {
      throw Error("the policy returned a " +
                  std::string(py::str(value.get_type().attr("__name__"))) + ", " + expected);
    }
    if (array.ndim() != 3 || array.shape(2) != dof || array.shape(1) < 1) {
      throw Error("the policy returned candidates of shape " + shapeText(array) + ", " + expected);
    }
    const double* data = array.data();
    const py::ssize_t k = array.shape(1);
    for (py::ssize_t i = 0; i < array.shape(0); ++i) {
      JointPath path;
      for (py::ssize_t t = 0; t < k; ++t)
        path.emplace_back(Eigen::Map<const Eigen::VectorXd>(data + (i * k + t) * dof, dof));
      out.push_back(std::move(path));
    }
  }
  if (out.empty()) throw Error("the policy returned no candidate, " + expected);
  if (static_cast<int>(out.size()) > call.candidates) {
    throw Error("the policy returned " + std::to_string(out.size()) +
                " candidates, more than n = " + std::to_string(call.candidates));
  }
  return out;
}

/// Keeps a worker thread's Python thread state from one policy call to the next (a fresh one
/// per call cost about 0.1 ms a task here) and deletes it when the thread ends.
struct KeptThreadState {
  bool kept{false};
  void keep(py::gil_scoped_acquire& gil) {
    if (kept) return;
    gil.inc_ref();
    kept = true;
  }
  ~KeptThreadState() {
    if (!kept) return;
    py::gil_scoped_acquire gil;
    gil.dec_ref();  // the count keep() added: this scope's end deletes the thread state
  }
};

/// The policy's call on one task, from a worker thread: the GIL is taken for it only.
std::vector<JointPath> callPolicy(PolicyCall& call, const evaluator::Task& task,
                                  nlohmann::json& details) {
  static thread_local KeptThreadState kept_state;
  py::gil_scoped_acquire gil;
  kept_state.keep(gil);
  try {
    py::dict arguments = taskDict(task, call);
    const auto t0 = std::chrono::steady_clock::now();
    py::object value = call.policy(arguments);
    details["policy_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return candidatesFrom(value, call);
  } catch (...) {
    std::lock_guard<std::mutex> lock(call.mutex);
    if (call.keep_failure && !call.failure) call.failure = std::current_exception();
    throw;
  }
}

/// The robot the suite's problems were made for, as the CLI's eval loads it (fmp's UR5e for a
/// file without robots rows).
RobotModel suiteRobot(const std::string& suite_path, const std::string& suite_name) {
  db::Database db = db::Database::open(suite_path, db::OpenMode::ReadOnly);
  const int64_t suite_id = evaluator::findSuite(db, suite_name).id;
  if (const std::optional<int64_t> id = generator::soleRobotId(db, suite_id))
    return generator::loadStoredRobot(db, *id, LinkMeshMode::Pieces);
  return RobotModel::fromUrdfFile(FMP_DEFAULT_URDF);
}

nlohmann::json settingsJson(const py::object& settings) {
  if (settings.is_none()) return nlohmann::json::object();
  if (!py::isinstance<py::dict>(settings)) {
    throw Error("settings: expected a dict, got a " +
                std::string(py::str(settings.get_type().attr("__name__"))));
  }
  std::string text;
  try {
    text = py::module_::import("json")
               .attr("dumps")(settings, py::arg("sort_keys") = true, py::arg("allow_nan") = false)
               .cast<std::string>();
  } catch (const py::error_already_set& e) {
    throw Error(std::string("settings: not JSON: ") + e.what());
  }
  return nlohmann::json::parse(text);
}

py::dict evaluate(const py::object& suite, const py::object& policy, const py::object& results,
                  const std::string& name, int n, const py::object& settings, uint64_t seed,
                  const std::string& suite_name, const std::string& checker,
                  const std::string& selection, bool goal_completion, double task_timeout_s,
                  int limit, double safety_distance_m, double max_step_rad, bool store_paths,
                  const std::string& on_error, const py::object& robot) {
  if (!PyCallable_Check(policy.ptr())) {
    throw Error("policy: expected a callable (task dict -> candidates [N, K, dof]), got a " +
                std::string(py::str(policy.get_type().attr("__name__"))));
  }
  if (on_error != "raise" && on_error != "record")
    throw Error("on_error '" + on_error + "': expected raise or record");
  evaluator::EvalSettings s;
  s.suite_path = pathText(suite);
  s.suite = suite_name;
  s.results_path = results.is_none() ? "" : pathText(results);
  evaluator::PlannerSpec spec = evaluator::externalPlannerSpec(name, n, settingsJson(settings));
  spec.checker = parseCheckerKind(checker, "checker");
  spec.selection = evaluator::parseSelection(selection);
  spec.goal_completion = goal_completion;
  s.planners = {spec};
  s.planner.best_of_n.safety_distance_m = safety_distance_m;
  s.metrics.max_step_rad = max_step_rad;
  s.workers = 1;
  s.isolation = WorkerIsolation::Threads;  // a Python callable cannot cross into a process
  s.seed = seed;
  s.task_timeout_s = task_timeout_s;
  s.limit = limit;
  s.store_paths = store_paths;
  s.stop_on_error = on_error == "raise";
  s.note = "fmp.evaluate";

  PolicyCall call;
  call.policy = policy;
  call.candidates = n;
  call.keep_failure = s.stop_on_error;
  std::shared_ptr<const RobotModel> model;
  if (robot.is_none()) {
    py::gil_scoped_release release;
    model = std::make_shared<const RobotModel>(suiteRobot(s.suite_path, s.suite));
  } else {
    model = robot.cast<const PyRobot&>().model;
  }
  call.robot = robot.is_none() ? py::cast(PyRobot{model}) : robot;
  call.dof = static_cast<int>(model->dof());
  const evaluator::PlannerFactory factory =
      [&call](const evaluator::PlannerSpec& p, const evaluator::PlannerConfig& config,
              evaluator::WorkerResources& worker) -> std::unique_ptr<evaluator::Planner> {
    return evaluator::makeExternalPlanner(
        p, config, worker.robot->dof(),
        [&call](const evaluator::Task& task, nlohmann::json& details) {
          return callPolicy(call, task, details);
        });
  };
  // The run goes on a thread of its own so that this (the main) thread can take Python's
  // signals: Ctrl-C stops the run after the task in flight, whose row is written, and raises
  // KeyboardInterrupt here (the rows so far stay; a later call resumes).
  std::atomic<bool> interrupted{false};
  const evaluator::EvalProgress stop_when_interrupted =
      [&interrupted](const evaluator::EvalProgressInfo& p) {
        if (interrupted && p.done < p.total)
          throw Interrupted(SIGINT, "fmp.evaluate, after " + std::to_string(p.done) + " of " +
                                        std::to_string(p.total) + " tasks");
      };
  evaluator::EvalReport report;
  std::exception_ptr run_failure;
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  {
    py::gil_scoped_release release;
    std::thread runner([&] {
      try {
        report = evaluator::runEvaluation(s, *model, factory, stop_when_interrupted);
      } catch (...) {
        run_failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex);
      done = true;
      finished.notify_all();
    });
    std::unique_lock<std::mutex> lock(mutex);
    while (!done) {
      finished.wait_for(lock, std::chrono::milliseconds(50));
      if (done || interrupted) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          std::lock_guard<std::mutex> failure_lock(call.mutex);
          call.interrupt = std::make_exception_ptr(py::error_already_set());
          interrupted = true;
        }
      }
      lock.lock();
    }
    lock.unlock();
    runner.join();
  }
  // The interrupt first, then the policy's own exception (its type and traceback), else fmp's.
  if (call.interrupt) std::rethrow_exception(call.interrupt);
  if (run_failure) {
    if (call.failure) std::rethrow_exception(call.failure);
    std::rethrow_exception(run_failure);
  }
  const evaluator::PlannerRunReport& run = report.runs.at(0);
  py::dict by_status;
  for (const auto& [status, count] : run.by_status) by_status[py::str(status)] = count;
  py::dict out;
  out["results"] = report.results_path;
  out["suite_hash"] = report.suite_hash;
  out["run_id"] = report.run_id;
  out["eval_run_id"] = run.eval_run_id;
  out["label"] = run.label;
  out["tasks"] = run.tasks;
  out["pending"] = run.pending;
  out["processed"] = run.processed;
  out["by_status"] = by_status;
  out["screen_rejected"] = run.screen_rejected;
  out["seconds"] = report.seconds;
  return out;
}

}  // namespace

void bindEvaluate(py::module_& m) {
  m.def("evaluate", &evaluate, py::arg("suite"), py::arg("policy"), py::arg("results"),
        py::arg("name"), py::arg("n") = 100, py::arg("settings") = py::none(), py::arg("seed") = 1,
        py::arg("suite_name") = "", py::arg("checker") = "spheres",
        py::arg("selection") = "first-valid", py::arg("goal_completion") = true,
        py::arg("task_timeout_s") = 60.0, py::arg("limit") = 0, py::arg("safety_distance_m") = 0.01,
        py::arg("max_step_rad") = 0.0, py::arg("store_paths") = true, py::arg("on_error") = "raise",
        py::arg("robot") = py::none(),
        "fmp.evaluate's engine (see fmp.evaluate): the policy's candidates through fmp eval's "
        "best-of-N, goal completion, Bullet judgement and eval_results rows.");
}

}  // namespace fmp::python
