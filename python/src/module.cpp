// The compiled module fmp._fmp: fmp::Error as fmp.Error, and the robot, checker, data and
// evaluate bindings.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "fmp/core/error.h"
#include "fmp/core/version.h"

namespace fmp::python {

std::string pathText(const py::object& path) {
  return py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
}

std::string shapeText(const py::array& array) {
  std::string text = "[";
  for (py::ssize_t i = 0; i < array.ndim(); ++i)
    text += (i ? ", " : "") + std::to_string(array.shape(i));
  return text + "]";
}

Configurations configurationsFrom(const DoubleArray& q, int dof, const std::string& what) {
  Configurations out;
  const bool ok = (q.ndim() == 1 && q.shape(0) == dof) || (q.ndim() == 2 && q.shape(1) == dof);
  if (!ok) {
    throw Error(what + " has shape " + shapeText(q) + ", expected [" + std::to_string(dof) +
                "] or [N, " + std::to_string(dof) + "]");
  }
  out.single = q.ndim() == 1;
  const py::ssize_t n = out.single ? 1 : q.shape(0);
  const double* data = q.data();
  out.rows.reserve(static_cast<size_t>(n));
  for (py::ssize_t i = 0; i < n; ++i)
    out.rows.emplace_back(Eigen::Map<const Eigen::VectorXd>(data + i * dof, dof));
  return out;
}

void checkWithinLimits(const RobotModel& robot, const Configurations& q, const std::string& what) {
  for (size_t i = 0; i < q.rows.size(); ++i) {
    if (robot.jointOutsideLimits(q.rows[i]) < 0) continue;
    try {
      robot.checkConfiguration(q.rows[i]);
    } catch (const Error& e) {
      throw Error(what + (q.single ? "" : "[" + std::to_string(i) + "]") + ": " + e.what());
    }
  }
}

}  // namespace fmp::python

PYBIND11_MODULE(_fmp, m) {
  namespace py = pybind11;
  m.doc() = "fmp's stage libraries (robot model, collision checkers, databases) for Python";
  // Every fmp::Error becomes fmp.Error (a RuntimeError) with fmp's one-line message.
  py::register_exception<fmp::Error>(m, "Error", PyExc_RuntimeError);
  m.attr("__version__") = fmp::codeVersion();
  fmp::python::bindRobot(m);
  fmp::python::bindChecker(m);
  fmp::python::bindData(m);
  fmp::python::bindEvaluate(m);
  fmp::python::bindPolicy(m);
  fmp::python::bindDataset(m);
}
