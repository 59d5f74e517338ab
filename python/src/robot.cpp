// fmp.Robot: a RobotModel from a URDF or a database's robots row; FK, Jacobians, limits, spheres.
#include <pybind11/stl.h>

#include <map>
#include <optional>

#include "bindings.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_model.h"
#include "fmp/db/database.h"
#include "fmp/generator/scene_store.h"

namespace fmp::python {
namespace {

const std::string& linkName(const RobotModel& robot, int link) {
  return robot.links()[static_cast<size_t>(link)].name;
}

PyRobot robotFromUrdf(const py::object& urdf, const std::vector<py::object>& package_paths,
                      const std::string& base_link, const std::string& tip_link,
                      const std::map<std::string, double>& hold, const py::object& config,
                      const std::string& link_meshes) {
  RobotLoadOptions options;
  for (const py::object& p : package_paths) options.package_paths.push_back(pathText(p));
  options.base_link = base_link;
  options.tip_link = tip_link;
  options.held_joint_values = hold;
  options.config_path = config.is_none() ? "" : pathText(config);
  const std::string urdf_path = urdf.is_none() ? std::string(FMP_DEFAULT_URDF) : pathText(urdf);
  options.link_meshes = linkMeshModeFromName(link_meshes);
  py::gil_scoped_release release;
  return {std::make_shared<const RobotModel>(RobotModel::fromUrdfFile(urdf_path, options))};
}

// The robots row `robot_id`; without one, the robot the problems were made for, else the
// database's only robots row.
PyRobot robotFromDb(const py::object& path_object, std::optional<int64_t> robot_id,
                    const std::string& link_meshes) {
  const LinkMeshMode mode = linkMeshModeFromName(link_meshes);
  const std::string path = pathText(path_object);
  py::gil_scoped_release release;
  db::Database db = db::Database::open(path, db::OpenMode::ReadOnly);
  if (!robot_id) robot_id = generator::soleRobotId(db);
  if (!robot_id) {
    db::Statement st = db.prepare("SELECT id FROM robots ORDER BY id");
    std::vector<int64_t> ids;
    while (st.step()) ids.push_back(st.columnInt64(0));
    if (ids.size() != 1) {
      std::string list;
      for (int64_t id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
      throw Error(path + (ids.empty() ? ": no robots row"
                                      : ": several robots rows (" + list + "): give robot_id"));
    }
    robot_id = ids.front();
  }
  return {std::make_shared<const RobotModel>(generator::loadStoredRobot(db, *robot_id, mode))};
}

// Row-major 4x4 of `pose` at `out`.
void writePose(const Eigen::Isometry3d& pose, double* out) {
  const Eigen::Matrix4d& m = pose.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[4 * r + c] = m(r, c);
}

std::vector<py::ssize_t> batchShape(const Configurations& q, std::vector<py::ssize_t> inner) {
  if (!q.single) inner.insert(inner.begin(), static_cast<py::ssize_t>(q.rows.size()));
  return inner;
}

py::dict fk(const PyRobot& self, const DoubleArray& q_array, bool check_limits) {
  const RobotModel& robot = *self.model;
  const Configurations q = configurationsFrom(q_array, robot.dof(), "fk: q");
  const auto links = static_cast<py::ssize_t>(robot.links().size());
  py::array_t<double> link_poses(batchShape(q, {links, 4, 4}));
  py::array_t<double> tool(batchShape(q, {4, 4}));
  double* link_out = link_poses.mutable_data();
  double* tool_out = tool.mutable_data();
  {
    py::gil_scoped_release release;
    KinematicsData data(robot);
    for (size_t i = 0; i < q.rows.size(); ++i) {
      if (check_limits) {
        forwardKinematics(robot, data, q.rows[i]);
      } else {
        forwardKinematicsUnchecked(robot, data, q.rows[i]);
      }
      for (py::ssize_t l = 0; l < links; ++l)
        writePose(data.base_T_link[static_cast<size_t>(l)],
                  link_out + (static_cast<py::ssize_t>(i) * links + l) * 16);
      writePose(endEffectorPose(robot, data), tool_out + static_cast<py::ssize_t>(i) * 16);
    }
  }
  py::dict out;
  out["links"] = link_poses;
  out["tool"] = tool;
  return out;
}

py::array_t<double> jacobian(const PyRobot& self, const DoubleArray& q_array,
                             const std::optional<std::string>& link,
                             const std::optional<DoubleArray>& point) {
  const RobotModel& robot = *self.model;
  const Configurations q = configurationsFrom(q_array, robot.dof(), "jacobian: q");
  const int link_index = link ? robot.linkIndex(*link) : robot.tipLink();
  Eigen::Vector3d point_link = Eigen::Vector3d::Zero();
  if (point) {
    if (point->ndim() != 1 || point->shape(0) != 3)
      throw Error("jacobian: point has shape " + shapeText(*point) + ", expected [3]");
    point_link = Eigen::Map<const Eigen::Vector3d>(point->data());
  }
  const int dof = robot.dof();
  py::array_t<double> out(batchShape(q, {6, dof}));
  double* data_out = out.mutable_data();
  {
    py::gil_scoped_release release;
    KinematicsData data(robot);
    for (size_t i = 0; i < q.rows.size(); ++i) {
      forwardKinematics(robot, data, q.rows[i]);
      const Eigen::Matrix<double, 6, Eigen::Dynamic> j =
          pointJacobian(robot, data, link_index, point_link);
      double* block = data_out + static_cast<py::ssize_t>(i) * 6 * dof;
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < dof; ++c) block[r * dof + c] = j(r, c);
    }
  }
  return out;
}

py::object withinLimits(const PyRobot& self, const DoubleArray& q_array) {
  const RobotModel& robot = *self.model;
  const Configurations q = configurationsFrom(q_array, robot.dof(), "within_limits: q");
  py::array_t<bool> out(static_cast<py::ssize_t>(q.rows.size()));
  bool* flags = out.mutable_data();
  for (size_t i = 0; i < q.rows.size(); ++i) flags[i] = robot.jointOutsideLimits(q.rows[i]) < 0;
  if (q.single) return py::bool_(flags[0]);
  return std::move(out);
}

py::array_t<double> randomConfigurations(const PyRobot& self, int64_t n, uint64_t seed) {
  if (n < 0) throw Error("random_configurations: n must be >= 0, got " + std::to_string(n));
  const RobotModel& robot = *self.model;
  py::array_t<double> out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(robot.dof())});
  double* data = out.mutable_data();
  Rng rng(seed);
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::VectorXd q = robot.randomConfiguration(rng);
    std::copy(q.data(), q.data() + q.size(), data + i * robot.dof());
  }
  return out;
}

py::tuple spheres(const PyRobot& self) {
  const RobotModel& robot = *self.model;
  std::vector<CollisionSphere> model;
  {
    py::gil_scoped_release release;
    model = robotSpheres(robot);
  }
  py::array_t<double> out({static_cast<py::ssize_t>(model.size()), py::ssize_t{5}});
  double* data = out.mutable_data();
  py::list names;
  for (size_t i = 0; i < model.size(); ++i) {
    const CollisionSphere& s = model[i];
    double* row = data + 5 * i;
    row[0] = s.body;
    row[1] = s.center_body.x();
    row[2] = s.center_body.y();
    row[3] = s.center_body.z();
    row[4] = s.radius_m;
    names.append(linkName(robot, s.body));
  }
  return py::make_tuple(out, names);
}

py::array_t<double> vectorArray(const Eigen::VectorXd& v) {
  return py::array_t<double>(v.size(), v.data());
}

}  // namespace

py::array_t<double> poseArray(const Eigen::Isometry3d& pose) {
  py::array_t<double> out({4, 4});
  writePose(pose, out.mutable_data());
  return out;
}

void bindRobot(py::module_& m) {
  py::class_<PyRobot>(m, "Robot", R"doc(
A robot model as fmp loads it (urdfdom + assimp): links, joints, limits, collision geometry.

Robot(urdf=None, package_paths=[], base_link="", tip_link="", hold={}, config=None,
      link_meshes="pieces") loads a URDF file (default: fmp's UR5e, robots/ur5e/ur5e.urdf).
Robot.from_db(path, robot_id=None) rebuilds the robot a database stored.
Poses are 4x4 homogeneous matrices in the planning base frame (metres); joint values in rad.
)doc")
      .def(py::init(&robotFromUrdf), py::arg("urdf") = py::none(),
           py::arg("package_paths") = std::vector<py::object>{}, py::arg("base_link") = "",
           py::arg("tip_link") = "", py::arg("hold") = std::map<std::string, double>{},
           py::arg("config") = py::none(), py::arg("link_meshes") = "pieces")
      .def_static("from_db", &robotFromDb, py::arg("path"), py::arg("robot_id") = py::none(),
                  py::arg("link_meshes") = "pieces",
                  "The robot of a robots row (default: the one the problems were made for, "
                  "else the only row), rebuilt from its stored URDF text and config.")
      .def_property_readonly("name", [](const PyRobot& r) { return r.model->name(); })
      .def_property_readonly("source", [](const PyRobot& r) { return r.model->source(); })
      .def_property_readonly("dof", [](const PyRobot& r) { return r.model->dof(); })
      .def_property_readonly("joint_names",
                             [](const PyRobot& r) { return r.model->chainJointNames(); })
      .def_property_readonly(
          "lower", [](const PyRobot& r) { return vectorArray(r.model->lowerLimits()); },
          "lower joint limits [dof] (rad, m for prismatic joints)")
      .def_property_readonly(
          "upper", [](const PyRobot& r) { return vectorArray(r.model->upperLimits()); },
          "upper joint limits [dof]")
      .def_property_readonly(
          "link_names",
          [](const PyRobot& r) {
            std::vector<std::string> names;
            for (const Link& l : r.model->links()) names.push_back(l.name);
            return names;
          },
          "every link, parents first (the order of fk()['links'])")
      .def_property_readonly(
          "bodies",
          [](const PyRobot& r) {
            std::vector<std::string> names;
            for (int b : r.model->bodies()) names.push_back(linkName(*r.model, b));
            return names;
          },
          "links that move as rigid bodies (fixed joints folded)")
      .def_property_readonly(
          "base_link", [](const PyRobot& r) { return linkName(*r.model, r.model->baseLink()); })
      .def_property_readonly(
          "tip_link", [](const PyRobot& r) { return linkName(*r.model, r.model->tipLink()); })
      .def_property_readonly("urdf_text", [](const PyRobot& r) { return r.model->urdfText(); })
      .def("fk", &fk, py::arg("q"), py::arg("check_limits") = true, R"doc(
Forward kinematics of q[dof] or q[N, dof]: {"links": [L, 4, 4] or [N, L, 4, 4] in link_names
order, "tool": [4, 4] or [N, 4, 4] (the tip link)}. Raises fmp.Error for a q outside the joint
limits unless check_limits=False.)doc")
      .def("jacobian", &jacobian, py::arg("q"), py::arg("link") = py::none(),
           py::arg("point") = py::none(), R"doc(
Geometric Jacobian [6, dof] (or [N, 6, dof]) of `point` (metres, in `link`'s frame; default the
origin of the tip link): rows 0-2 linear, 3-5 angular velocity, both in the base frame.)doc")
      .def("within_limits", &withinLimits, py::arg("q"),
           "bool (or bool[N]): finite and inside the joint limits (1e-6 tolerance)")
      .def("random_configurations", &randomConfigurations, py::arg("n"), py::arg("seed") = 0,
           "n uniform configurations [n, dof] inside the limits (fmp's seeded generator)")
      .def("spheres", &spheres, R"doc(
The sphere model (stored in the robot config, else fmp's default fit): (array [M, 5] of (body
link index, x, y, z, radius) in the body's frame in metres, list of M body link names).)doc")
      .def("__repr__", [](const PyRobot& r) {
        return "<fmp.Robot '" + r.model->name() + "', " + std::to_string(r.model->dof()) +
               " dof, " + r.model->source() + ">";
      });
}

}  // namespace fmp::python
