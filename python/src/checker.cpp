// fmp.Checker: a collision checker (Bullet or the screened sphere tier) on numpy batches.
#include <pybind11/stl.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "bindings.h"
#include "fmp/core/collision_checker.h"
#include "fmp/core/error.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/generator/scene_store.h"
#include "scene.h"

namespace fmp::python {
namespace {

/// One checker and the robot it refers to. Calls release the GIL and take `mutex` (a checker
/// holds per-query state), so threads share it safely; a thread that wants parallel checks
/// makes its own Checker.
struct PyChecker {
  std::shared_ptr<const RobotModel> robot;
  std::unique_ptr<CollisionChecker> checker;
  std::vector<Obstacle> obstacles;
  std::mutex mutex;
};

// Obstacles from a Scene, a list of obstacle dicts (generator::obstaclesFromJson's format;
// numpy arrays inside are read as lists), or None (no obstacles).
std::vector<Obstacle> obstaclesFrom(const py::object& scene) {
  if (scene.is_none()) return {};
  if (py::isinstance<PyScene>(scene)) return scene.cast<const PyScene&>().scene.obstacles;
  const py::object to_list = py::cpp_function([](const py::object& o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error("obstacles: a value of type " +
                         std::string(py::str(o.get_type().attr("__name__"))) +
                         " is not JSON (give numbers, strings, lists and dicts)");
  });
  const std::string text = py::module_::import("json")
                               .attr("dumps")(scene, py::arg("default") = to_list)
                               .cast<std::string>();
  return generator::obstaclesFromJson(nlohmann::json::parse(text), "obstacles");
}

py::object boolResult(const Configurations& q, const std::vector<char>& free) {
  if (q.single) return py::bool_(free.at(0) != 0);
  py::array_t<bool> out(static_cast<py::ssize_t>(free.size()));
  bool* data = out.mutable_data();
  for (size_t i = 0; i < free.size(); ++i) data[i] = free[i] != 0;
  return std::move(out);
}

py::object valid(PyChecker& self, const DoubleArray& q_array) {
  const Configurations q = configurationsFrom(q_array, self.robot->dof(), "valid: q");
  checkWithinLimits(*self.robot, q, "valid: q");
  std::vector<char> free;
  {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(self.mutex);
    BatchOptions options;
    options.stop_at_first = false;
    const BatchResult result = self.checker->checkBatch(q.rows, options);
    free.reserve(result.flagged.size());
    for (char flag : result.flagged) free.push_back(flag ? 0 : 1);
  }
  return boolResult(q, free);
}

py::object motionsFree(PyChecker& self, const DoubleArray& a_array, const DoubleArray& b_array,
                       double resolution) {
  if (!(resolution > 0))
    throw Error("motions_free: resolution must be > 0 rad, got " + std::to_string(resolution));
  const Configurations a = configurationsFrom(a_array, self.robot->dof(), "motions_free: a");
  const Configurations b = configurationsFrom(b_array, self.robot->dof(), "motions_free: b");
  if (a.rows.size() != b.rows.size() || a.single != b.single) {
    throw Error("motions_free: a has shape " + shapeText(a_array) + " but b has shape " +
                shapeText(b_array));
  }
  checkWithinLimits(*self.robot, a, "motions_free: a");
  checkWithinLimits(*self.robot, b, "motions_free: b");
  std::vector<char> free(a.rows.size());
  {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(self.mutex);
    for (size_t i = 0; i < a.rows.size(); ++i)
      free[i] = self.checker->segmentFree(a.rows[i], b.rows[i], resolution) ? 1 : 0;
  }
  return boolResult(a, free);
}

py::object distances(PyChecker& self, const DoubleArray& q_array, double threshold) {
  if (!(threshold > 0))
    throw Error("distances: threshold must be > 0 m, got " + std::to_string(threshold));
  const Configurations q = configurationsFrom(q_array, self.robot->dof(), "distances: q");
  checkWithinLimits(*self.robot, q, "distances: q");
  py::array_t<double> out(static_cast<py::ssize_t>(q.rows.size()));
  double* data = out.mutable_data();
  {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(self.mutex);
    for (size_t i = 0; i < q.rows.size(); ++i)
      data[i] = self.checker->sceneDistance(q.rows[i], threshold).distance_m;
  }
  if (q.single) return py::float_(data[0]);
  return std::move(out);
}

py::object screenStats(PyChecker& self) {
  std::lock_guard<std::mutex> lock(self.mutex);
  const auto* screened = dynamic_cast<const ScreenedChecker*>(self.checker.get());
  if (!screened) return py::none();
  const ScreenStats& s = screened->screenStats();
  py::dict out;
  out["configurations"] = s.configurations;
  out["flagged"] = s.flagged;
  out["cleared"] = s.cleared;
  out["pairs_to_bullet"] = s.pairs_to_bullet;
  out["distance_queries_to_bullet"] = s.distance_queries_to_bullet;
  return std::move(out);
}

std::unique_ptr<PyChecker> makePyChecker(const PyRobot& robot, const py::object& scene,
                                         const std::string& tier) {
  auto out = std::make_unique<PyChecker>();
  out->robot = robot.model;
  const CheckerKind kind = parseCheckerKind(tier, "tier");
  out->obstacles = obstaclesFrom(scene);
  py::gil_scoped_release release;
  out->checker = makeChecker(kind, *out->robot);
  out->checker->setObstacles(out->obstacles);
  return out;
}

}  // namespace

void bindChecker(py::module_& m) {
  py::class_<PyChecker>(m, "Checker", R"doc(
A collision checker for one robot in one scene: fmp's checkers as the CLI uses them.

Checker(robot, scene=None, tier="spheres"): `scene` is a Scene (Database.scene(id)), a list of
obstacle dicts (the scenes.obstacles_json format: {"name", "kind", size fields, "pose": {"xyz",
"quat_wxyz"}}, in the robot base frame), or None. tier "bullet" is Bullet (exact); "spheres" is
the screened sphere tier (--checker spheres): the sphere model clears what it can and Bullet
decides the rest, so its answers are Bullet's. Every call takes q[dof] or q[N, dof] (rad),
raises fmp.Error for a q outside the joint limits, and runs in C++ without the GIL.
)doc")
      .def(py::init(&makePyChecker), py::arg("robot"), py::arg("scene") = py::none(),
           py::arg("tier") = "spheres")
      .def_property_readonly("tier",
                             [](const PyChecker& c) { return checkerKindName(c.checker->kind()); })
      .def_property_readonly("obstacle_count",
                             [](const PyChecker& c) { return c.obstacles.size(); })
      .def_property_readonly(
          "obstacles",
          [](const PyChecker& c) { return jsonToPython(generator::obstaclesToJson(c.obstacles)); })
      .def("valid", &valid, py::arg("q"),
           "bool[N] (bool for q[dof]): free of scene and self collision")
      .def("motions_free", &motionsFree, py::arg("a"), py::arg("b"), py::arg("resolution") = 0.01,
           R"doc(
bool[N]: every configuration a + (b - a) i/n, i = 1..n, n = ceil(max_j |b_j - a_j| / resolution),
is free (fmp's motion rule: a itself is not checked; check it with valid()).)doc")
      .def("distances", &distances, py::arg("q"), py::arg("threshold") = 1.0,
           "float[N]: minimum signed robot-scene distance (m, negative: penetration), exact below "
           "`threshold` and equal to it beyond")
      .def("__repr__",
           [](const PyChecker& c) {
             return std::string("<fmp.Checker ") + checkerKindName(c.checker->kind()) + ", '" +
                    c.robot->name() + "', " + std::to_string(c.obstacles.size()) + " obstacles>";
           })
      .def("screen_stats", &screenStats,
           "the sphere tier's counters (configurations, flagged, cleared, ...); None for bullet");
}

}  // namespace fmp::python
