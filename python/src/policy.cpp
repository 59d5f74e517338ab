// fmp.Policy: a trained Flow Motion Policy planning on a sensor's point cloud (numpy or a file),
// the self-filter, best-of-N and goal completion of `fmp plan --cloud`.
#include "fmp/policy/policy.h"

#include <pybind11/stl.h>

#include <filesystem>
#include <mutex>

#include "bindings.h"
#include "fmp/core/error.h"
#include "fmp/evaluator/cloud_plan.h"
#include "fmp/policy/model_path.h"

namespace fmp::python {
namespace {

/// Any array-like of numbers, read as C-ordered float32 (a copy only where it must convert).
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

/// One loaded model and its robot. Calls release the GIL and take `mutex` (a FlowPolicy is not
/// thread-safe); a thread that wants parallel planning makes its own Policy.
struct PyPolicy {
  std::shared_ptr<const RobotModel> robot;
  std::unique_ptr<policy::FlowPolicy> policy;
  std::string model_path;
  std::mutex mutex;
};

std::unique_ptr<PyPolicy> makePolicy(const py::object& model, const py::object& robot,
                                     const std::string& device) {
  auto p = std::make_unique<PyPolicy>();
  p->model_path = policy::resolveModelPath(
      pathText(model),
      (std::filesystem::path(FMP_DEFAULT_URDF).parent_path().parent_path().parent_path() / "models")
          .string(),
      "model");
  p->robot = robot.is_none()
                 ? std::make_shared<const RobotModel>(RobotModel::fromUrdfFile(FMP_DEFAULT_URDF))
                 : robot.cast<const PyRobot&>().model;
  py::gil_scoped_release release;
  p->policy = policy::FlowPolicy::load(p->model_path, *p->robot, device);
  return p;
}

/// A cloud given as an array [P, 3] (base frame, m) or as a .npy/.ply path.
std::vector<Eigen::Vector3f> cloudFrom(const py::object& cloud, const std::string& what) {
  if (py::isinstance<py::str>(cloud) || py::hasattr(cloud, "__fspath__")) {
    const std::string path = pathText(cloud);
    py::gil_scoped_release release;
    return evaluator::readPointCloud(path);
  }
  const FloatArray a = FloatArray::ensure(cloud);
  if (!a) {
    throw Error(what + ": expected an array [P, 3] of numbers or a .npy/.ply path, got a " +
                std::string(py::str(cloud.get_type().attr("__name__"))));
  }
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw Error(what + " has shape " + shapeText(a) + ", expected [P, 3]");
  const float* data = a.data();
  std::vector<Eigen::Vector3f> points(static_cast<size_t>(a.shape(0)));
  for (size_t i = 0; i < points.size(); ++i)
    points[i] = Eigen::Vector3f(data[3 * i], data[3 * i + 1], data[3 * i + 2]);
  return points;
}

/// One configuration q[dof]; throws naming `what` and the shapes otherwise.
Eigen::VectorXd configurationFrom(const DoubleArray& q, int dof, const std::string& what) {
  const Configurations c = configurationsFrom(q, dof, what);
  if (!c.single)
    throw Error(what + " has shape " + shapeText(q) + ", expected [" + std::to_string(dof) + "]");
  return c.rows.front();
}

py::array_t<float> pointsArray(const std::vector<Eigen::Vector3f>& points) {
  py::array_t<float> out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  float* data = out.mutable_data();
  for (size_t i = 0; i < points.size(); ++i) {
    for (int d = 0; d < 3; ++d) data[3 * i + static_cast<size_t>(d)] = points[i][d];
  }
  return out;
}

py::dict planResult(const evaluator::CloudPlanResult& r, int dof) {
  py::array_t<double> path({static_cast<py::ssize_t>(r.path.size()), py::ssize_t{dof}});
  double* data = path.mutable_data();
  for (size_t i = 0; i < r.path.size(); ++i) {
    for (int j = 0; j < dof; ++j)
      data[i * static_cast<size_t>(dof) + static_cast<size_t>(j)] = r.path[i][j];
  }
  py::dict times;
  times["filter_s"] = r.times.filter_s;
  times["obstacles_s"] = r.times.obstacles_s;
  times["sample_s"] = r.times.sample_s;
  times["select_s"] = r.times.select_s;
  times["complete_s"] = r.times.complete_s;
  times["total_s"] = r.times.total_s;
  py::dict d;
  d["path"] = path;
  d["satisfied"] = r.satisfied;
  d["chosen"] = r.chosen;
  d["candidates"] = r.candidates;
  d["goal_completion"] = r.goal_completion;
  d["step_rad"] = r.step_rad;
  d["points_in"] = r.points_in;
  d["points_removed"] = r.points_removed;
  d["points_invalid"] = r.points_invalid;
  d["points_kept"] = r.points_kept;
  d["voxels"] = r.voxels;
  d["obstacles"] = r.obstacles;
  d["times"] = times;
  return d;
}

py::dict plan(PyPolicy& self, const py::object& cloud_object, const DoubleArray& start_array,
              const DoubleArray& goal_array, int n, uint64_t seed, double margin, double voxel,
              int steps, double noise_scale) {
  const int dof = self.robot->dof();
  const std::vector<Eigen::Vector3f> cloud = cloudFrom(cloud_object, "plan: cloud");
  const Eigen::VectorXd start = configurationFrom(start_array, dof, "plan: start");
  const Eigen::VectorXd goal = configurationFrom(goal_array, dof, "plan: goal");
  evaluator::CloudPlanSettings settings;
  settings.margin_m = margin;
  settings.voxel_m = voxel;
  settings.sample.candidates = n;
  settings.sample.seed = seed;
  settings.sample.flow_steps = steps;
  settings.sample.noise_scale = noise_scale;
  evaluator::CloudPlanResult result;
  {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(self.mutex);
    result = evaluator::planOnCloud(*self.policy, *self.robot, cloud, start, goal, settings);
  }
  return planResult(result, dof);
}

py::array_t<float> removeRobotPoints(PyPolicy& self, const py::object& cloud_object,
                                     const DoubleArray& q_array, double margin) {
  const std::vector<Eigen::Vector3f> cloud = cloudFrom(cloud_object, "remove_robot_points: cloud");
  const Eigen::VectorXd q = configurationFrom(q_array, self.robot->dof(), "remove_robot_points: q");
  evaluator::SelfFilterResult kept;
  {
    py::gil_scoped_release release;
    kept = evaluator::removeRobotPoints(*self.robot, q, cloud, margin);
  }
  return pointsArray(kept.kept);
}

}  // namespace

void bindPolicy(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy", R"doc(
A trained Flow Motion Policy (a model file from `fmp train`, or a shipped model's name such as
"ur5e-fmp") for `robot` (an fmp.Robot; None: fmp's UR5e) on `device` ("cpu" or "cuda").
plan() is `fmp plan --cloud` on a numpy cloud.)doc")
      .def(py::init(&makePolicy), py::arg("model"), py::arg("robot") = py::none(),
           py::arg("device") = "cpu")
      .def("plan", &plan, py::arg("cloud"), py::arg("start"), py::arg("goal"), py::arg("n") = 100,
           py::arg("seed") = 1, py::arg("margin") = evaluator::kDefaultSelfFilterMargin_m,
           py::arg("voxel") = evaluator::kDefaultCloudVoxel_m, py::arg("steps") = 20,
           py::arg("noise_scale") = 1.0, R"doc(
Plans from start to goal (float64 [dof], rad) in the scene `cloud` shows: float [P, 3] in the
robot base frame (m), or a .npy/.ply path. The robot's own points (within `margin` m of its
sphere model at the start) are removed; the rest is the policy's scene cloud and, as voxels of
`voxel` m merged into boxes, the obstacles of best-of-N over `n` candidates (seeded by `seed`,
`steps` Euler steps, initial noise `noise_scale`); a satisfied choice is completed to the goal at
the model's step. Returns a dict: path float64 [K, dof] (starting at start), satisfied, chosen,
candidates, goal_completion, step_rad, points_in, points_removed, points_invalid, points_kept,
voxels, obstacles, times (filter_s, obstacles_s, sample_s, select_s, complete_s, total_s).)doc")
      .def("remove_robot_points", &removeRobotPoints, py::arg("cloud"), py::arg("q"),
           py::arg("margin") = evaluator::kDefaultSelfFilterMargin_m, R"doc(
The points of `cloud` (float [P, 3], base frame, m, or a .npy/.ply path) farther than `margin` m
from every sphere of the robot's sphere model at q (float64 [dof]), and finite, as float32
[P', 3] in their order.)doc")
      .def_property_readonly("model_path", [](const PyPolicy& p) { return p.model_path; })
      .def_property_readonly("max_step_rad",
                             [](const PyPolicy& p) { return p.policy->maxStepRad(); })
      .def_property_readonly("robot", [](const PyPolicy& p) { return PyRobot{p.robot}; })
      .def("__repr__", [](const PyPolicy& p) {
        return "<fmp.Policy " + p.model_path + ", " + p.policy->head() + " head, robot " +
               p.robot->name() + ">";
      });
}

}  // namespace fmp::python
