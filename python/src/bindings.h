// Shared pieces of the fmp Python module: numpy conversions and the objects Python holds.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp::python {

namespace py = pybind11;

/// Any array-like of numbers, read as C-ordered float64 (a copy only where it must convert).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A robot model shared by the Python objects that need it (a Checker keeps its robot alive).
struct PyRobot {
  std::shared_ptr<const RobotModel> model;
};

/// Configurations given as q[dof] (one, `single`) or q[N, dof] (N rows).
struct Configurations {
  std::vector<Eigen::VectorXd> rows;
  bool single{false};
};

/// Reads q[dof] or q[N, dof]; throws fmp::Error naming `what` and both shapes otherwise.
Configurations configurationsFrom(const DoubleArray& q, int dof, const std::string& what);

/// Throws fmp::Error naming `what`, the row and the joint when a row is not finite or lies
/// outside the joint limits (RobotModel::checkConfiguration, with the row index in front).
void checkWithinLimits(const RobotModel& robot, const Configurations& q, const std::string& what);

/// A str or os.PathLike (pathlib.Path) as a path string.
std::string pathText(const py::object& path);

/// A pose as a row-major float64 [4, 4] array.
py::array_t<double> poseArray(const Eigen::Isometry3d& pose);

/// The shape as text for messages: "[3, 6]".
std::string shapeText(const py::array& array);

void bindRobot(py::module_& m);
void bindChecker(py::module_& m);
void bindData(py::module_& m);
void bindEvaluate(py::module_& m);
void bindPolicy(py::module_& m);
void bindDataset(py::module_& m);

}  // namespace fmp::python
