// fmp._fmp.Database: a read-only fmp database whose array blobs come out as numpy arrays; Scene.
#include <pybind11/stl.h>

#include <algorithm>
#include <mutex>

#include "bindings.h"
#include "fmp/core/error.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"
#include "scene.h"

namespace fmp::python {

py::object jsonToPython(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(value.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(value.get<uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(value.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(value.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const nlohmann::json& item : value) out.append(jsonToPython(item));
      return std::move(out);
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (const auto& [key, item] : value.items()) out[py::str(key)] = jsonToPython(item);
      return std::move(out);
    }
    default:
      return py::none();  // binary and discarded values do not occur in fmp's JSON
  }
}

namespace {

/// A read-only connection. SQLite connections are not shared between threads in fmp, so every
/// call holds the GIL and `mutex`.
struct PyDatabase {
  db::Database db;
  std::mutex mutex;
};

template <class T>
py::array_t<T> numpyArray(const std::vector<T>& values, const std::vector<int64_t>& shape) {
  std::vector<py::ssize_t> dims(shape.begin(), shape.end());
  py::array_t<T> out(dims);
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

// A blob with its shape beside it, as numpy: int32 for a `*faces` column, else float32 or
// float64 by the bytes per element (the rule of `fmp db query`).
py::object blobArray(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                     const std::string& name, const std::string& where) {
  const std::vector<int64_t> shape = db::shapeFromJson(shape_json, where);
  int64_t elements = 1;
  for (int64_t d : shape) elements *= d;
  db::DType dtype = db::DType::Float64;
  if (name.size() >= 5 && name.compare(name.size() - 5, 5, "faces") == 0) {
    dtype = db::DType::Int32;
  } else if (elements > 0 && static_cast<int64_t>(bytes.size()) == 4 * elements) {
    dtype = db::DType::Float32;
  }
  const db::Array array = db::makeArray(dtype, bytes, shape_json, where);
  switch (dtype) {
    case db::DType::Int32:
      return numpyArray(db::toI32(array, where), shape);
    case db::DType::Float32:
      return numpyArray(db::toF32(array, where), shape);
    default:
      return numpyArray(db::toF64(array, where), shape);
  }
}

void bindParameter(db::Statement& st, int index, const py::handle& value) {
  if (value.is_none()) {
    st.bindNull(index);
  } else if (py::isinstance<py::bool_>(value) || py::isinstance<py::int_>(value)) {
    st.bind(index, value.cast<int64_t>());
  } else if (py::isinstance<py::float_>(value)) {
    st.bind(index, value.cast<double>());
  } else if (py::isinstance<py::str>(value)) {
    st.bind(index, value.cast<std::string>());
  } else if (py::isinstance<py::bytes>(value)) {
    const std::string raw = value.cast<std::string>();
    st.bindBlob(index, raw.data(), raw.size());
  } else {
    throw Error("query: parameter " + std::to_string(index) + " has type " +
                std::string(py::str(value.get_type().attr("__name__"))) +
                " (give None, int, float, str or bytes)");
  }
}

// Every row as a dict. A blob column X with X_shape in the result becomes a numpy array and
// X_shape is left out; other blobs are bytes.
py::list query(PyDatabase& self, const std::string& sql, const py::sequence& params) {
  std::lock_guard<std::mutex> lock(self.mutex);
  db::Statement st = self.db.prepare(sql);
  for (size_t i = 0; i < params.size(); ++i) bindParameter(st, static_cast<int>(i + 1), params[i]);
  const int columns = st.columnCount();
  std::vector<std::string> names;
  for (int c = 0; c < columns; ++c) names.push_back(st.columnName(c));
  std::vector<int> shape_of(static_cast<size_t>(columns), -1);
  std::vector<char> is_shape(static_cast<size_t>(columns), 0);
  for (int c = 0; c < columns; ++c) {
    const auto it = std::find(names.begin(), names.end(), names[static_cast<size_t>(c)] + "_shape");
    if (it == names.end()) continue;
    shape_of[static_cast<size_t>(c)] = static_cast<int>(it - names.begin());
    is_shape[static_cast<size_t>(it - names.begin())] = 1;
  }
  py::list rows;
  int64_t row = 0;
  while (st.step()) {
    ++row;
    py::dict out;
    for (int c = 0; c < columns; ++c) {
      const std::string& name = names[static_cast<size_t>(c)];
      if (is_shape[static_cast<size_t>(c)]) continue;
      switch (st.columnType(c)) {
        case db::ColumnType::Null:
          out[py::str(name)] = py::none();
          break;
        case db::ColumnType::Integer:
          out[py::str(name)] = py::int_(st.columnInt64(c));
          break;
        case db::ColumnType::Float:
          out[py::str(name)] = py::float_(st.columnDouble(c));
          break;
        case db::ColumnType::Text:
          out[py::str(name)] = py::str(st.columnText(c));
          break;
        case db::ColumnType::Blob: {
          const int s = shape_of[static_cast<size_t>(c)];
          const std::vector<uint8_t> bytes = st.columnBlob(c);
          if (s >= 0 && st.columnType(s) == db::ColumnType::Text) {
            out[py::str(name)] =
                blobArray(bytes, st.columnText(s), name,
                          self.db.path() + ": column '" + name + "', row " + std::to_string(row));
          } else {
            out[py::str(name)] =
                py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
          }
          break;
        }
      }
    }
    // A shape column whose blob is NULL (or absent) is kept as text.
    for (int c = 0; c < columns; ++c) {
      if (!is_shape[static_cast<size_t>(c)]) continue;
      const std::string base =
          names[static_cast<size_t>(c)].substr(0, names[static_cast<size_t>(c)].size() - 6);
      if (out.contains(py::str(base)) && !out[py::str(base)].is_none()) continue;
      out[py::str(names[static_cast<size_t>(c)])] =
          st.columnIsNull(c) ? py::object(py::none()) : py::object(py::str(st.columnText(c)));
    }
    rows.append(out);
  }
  return rows;
}

PyScene scene(PyDatabase& self, int64_t id) {
  std::lock_guard<std::mutex> lock(self.mutex);
  return {id, generator::loadScene(self.db, id)};
}

}  // namespace

void bindData(py::module_& m) {
  py::class_<PyScene>(m, "Scene", R"doc(
One stored scene (Database.scene(id)), everything in the robot base frame, metres: obstacles as
dicts (the scenes.obstacles_json format), the point cloud float32 [P, 3], the merged surface
mesh, where the robot stood (base_pose = world_T_base) and the generator's metadata.
)doc")
      .def_property_readonly("id", [](const PyScene& s) { return s.id; })
      .def_property_readonly("family", [](const PyScene& s) { return s.scene.family; })
      .def_property_readonly("obstacles",
                             [](const PyScene& s) {
                               return jsonToPython(generator::obstaclesToJson(s.scene.obstacles));
                             })
      .def_property_readonly("obstacle_count",
                             [](const PyScene& s) { return s.scene.obstacles.size(); })
      .def_property_readonly(
          "points",
          [](const PyScene& s) {
            py::array_t<float> out(
                {static_cast<py::ssize_t>(s.scene.points.size()), py::ssize_t{3}});
            float* data = out.mutable_data();
            for (size_t i = 0; i < s.scene.points.size(); ++i)
              for (int k = 0; k < 3; ++k)
                data[3 * i + static_cast<size_t>(k)] = s.scene.points[i][k];
            return out;
          })
      .def_property_readonly(
          "mesh_vertices",
          [](const PyScene& s) {
            const auto& v = s.scene.mesh.vertices;
            py::array_t<double> out({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}});
            double* data = out.mutable_data();
            for (size_t i = 0; i < v.size(); ++i)
              for (int k = 0; k < 3; ++k) data[3 * i + static_cast<size_t>(k)] = v[i][k];
            return out;
          })
      .def_property_readonly(
          "mesh_faces",
          [](const PyScene& s) {
            const auto& f = s.scene.mesh.faces;
            py::array_t<int32_t> out({static_cast<py::ssize_t>(f.size()), py::ssize_t{3}});
            int32_t* data = out.mutable_data();
            for (size_t i = 0; i < f.size(); ++i)
              for (int k = 0; k < 3; ++k) data[3 * i + static_cast<size_t>(k)] = f[i][k];
            return out;
          })
      .def_property_readonly("base_pose",
                             [](const PyScene& s) { return poseArray(s.scene.world_T_base); })
      .def_property_readonly("metadata",
                             [](const PyScene& s) { return jsonToPython(s.scene.metadata); })
      .def("__repr__", [](const PyScene& s) {
        return "<fmp.Scene " + std::to_string(s.id) + " '" + s.scene.family + "', " +
               std::to_string(s.scene.obstacles.size()) + " obstacles, " +
               std::to_string(s.scene.points.size()) + " points>";
      });

  py::class_<PyDatabase>(m, "Database", "A read-only fmp database (the C++ handle under fmp.open).")
      .def(py::init([](const py::object& path) {
             return std::unique_ptr<PyDatabase>(
                 new PyDatabase{db::Database::open(pathText(path), db::OpenMode::ReadOnly), {}});
           }),
           py::arg("path"))
      .def_property_readonly("path", [](const PyDatabase& d) { return d.db.path(); })
      .def("query", &query, py::arg("sql"), py::arg("params") = py::list(), R"doc(
Rows of one SQL statement as dicts (read-only). A blob column X whose X_shape is also selected
comes back as a numpy array (int32 for *faces, else float32/float64 by its bytes) and X_shape is
left out; `params` bind ?1, ?2, ... (None, int, float, str, bytes).)doc")
      .def("scene", &scene, py::arg("id"), "scene `id` (raises fmp.Error when there is none)");
}

}  // namespace fmp::python
