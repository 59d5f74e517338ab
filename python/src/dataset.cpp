// fmp._fmp.TrainingData: the samples `fmp train` builds (policy::TrainingData), for
// fmp.torch.TrajectoryDataset; and the trainer's own batch, to check them against.
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>

#include "bindings.h"
#include "fmp/core/error.h"
#include "fmp/policy/training_data.h"

namespace fmp::python {
namespace {

/// The Python side's TrainingData: the data and the robot it keeps alive.
struct PyTrainingData {
  std::shared_ptr<const RobotModel> robot;
  std::unique_ptr<policy::TrainingData> data;
};

policy::TrainSettings settingsFrom(const py::object& db, const std::string& settings_json) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(settings_json);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("TrajectoryDataset settings: not JSON (") + e.what() + ")");
  }
  policy::TrainSettings s = policy::TrainSettings::fromJson(j, "TrajectoryDataset settings");
  s.db_path = pathText(db);
  return s;
}

py::array_t<float> floats(const float* data, std::vector<py::ssize_t> shape) {
  py::array_t<float> out(shape);
  std::copy(data, data + out.size(), out.mutable_data());
  return out;
}

py::array_t<double> doubles(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

policy::SampleKey keyFrom(const py::handle& key) {
  if (py::isinstance<py::int_>(key)) return {key.cast<int64_t>(), 0.0, 0.0};
  if (py::isinstance<py::tuple>(key) || py::isinstance<py::list>(key)) {
    const py::sequence seq = key.cast<py::sequence>();
    if (seq.size() == 3)
      return {seq[0].cast<int64_t>(), seq[1].cast<double>(), seq[2].cast<double>()};
  }
  throw Error("sample key " + std::string(py::repr(key)) +
              ": expected an index or (index, scene_yaw, shift)");
}

py::tuple keyTuple(const policy::SampleKey& k) {
  return py::make_tuple(k.index, k.scene_yaw, k.shift);
}

/// The samples of `keys`, stacked: scene_points [B, Ns, 3], robot_points [B, Nr, 3], q and goal
/// [B, dof], target [B, H, dof], mask [B, H] (float32), and the ids (int64 [B]).
py::dict samples(const PyTrainingData& self, const std::string& split_name, const py::list& keys) {
  const policy::Split split = policy::parseSplit(split_name);
  std::vector<policy::SampleKey> ks;
  for (const py::handle& k : keys) ks.push_back(keyFrom(k));
  const policy::ModelConfig& c = self.data->settings().model;
  const py::ssize_t b = static_cast<py::ssize_t>(ks.size()), ns = c.scene_points,
                    nr = c.robot_points, dof = c.dof, h = c.chunk;
  py::array_t<float> scene({b, ns, py::ssize_t{3}}), robot({b, nr, py::ssize_t{3}}), q({b, dof}),
      goal({b, dof}), target({b, h, dof}), mask({b, h});
  py::array_t<int64_t> traj_id(b), problem_id(b), scene_id(b), waypoint(b);
  {
    float *sp = scene.mutable_data(), *rp = robot.mutable_data(), *qp = q.mutable_data(),
          *gp = goal.mutable_data(), *tp = target.mutable_data(), *mp = mask.mutable_data();
    int64_t *ip = traj_id.mutable_data(), *pp = problem_id.mutable_data(),
            *cp = scene_id.mutable_data(), *wp = waypoint.mutable_data();
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < b; ++i) {
      const policy::TrainingSample s = self.data->sample(split, ks[static_cast<size_t>(i)]);
      std::copy(s.scene_points.begin(), s.scene_points.end(), sp + i * ns * 3);
      std::copy(s.robot_points.begin(), s.robot_points.end(), rp + i * nr * 3);
      std::copy(s.q.begin(), s.q.end(), qp + i * dof);
      std::copy(s.goal.begin(), s.goal.end(), gp + i * dof);
      std::copy(s.target.begin(), s.target.end(), tp + i * h * dof);
      std::copy(s.mask.begin(), s.mask.end(), mp + i * h);
      ip[i] = s.trajectory_id;
      pp[i] = s.problem_id;
      cp[i] = s.scene_id;
      wp[i] = s.waypoint;
    }
  }
  py::dict d;
  d["scene_points"] = scene;
  d["robot_points"] = robot;
  d["q"] = q;
  d["goal"] = goal;
  d["target"] = target;
  d["mask"] = mask;
  d["trajectory_id"] = traj_id;
  d["problem_id"] = problem_id;
  d["scene_id"] = scene_id;
  d["waypoint"] = waypoint;
  return d;
}

py::dict stepBatch(const PyTrainingData& self, int step) {
  if (step < 0) throw Error("step " + std::to_string(step) + ": expected >= 0");
  const policy::StepBatch b = self.data->stepBatch(step);
  py::list keys;
  for (const policy::SampleKey& k : b.keys) keys.append(keyTuple(k));
  py::dict d;
  d["keys"] = keys;
  d["scene_of"] = b.scene_of;
  d["scenes"] = b.scenes;
  d["scene_yaw"] = b.scene_yaw;
  return d;
}

py::dict trainerBatch(const py::object& db, const std::string& settings_json, const PyRobot& robot,
                      int step) {
  const policy::TrainSettings s = settingsFrom(db, settings_json);
  std::map<std::string, policy::FloatArray> batch;
  {
    py::gil_scoped_release release;
    batch = policy::trainerBatch(s, *robot.model, step);
  }
  py::dict d;
  for (const auto& [name, a] : batch) {
    std::vector<py::ssize_t> shape(a.shape.begin(), a.shape.end());
    d[py::str(name)] = floats(a.values.data(), shape);
  }
  return d;
}

}  // namespace

void bindDataset(py::module_& m) {
  py::class_<PyTrainingData>(m, "TrainingData", R"doc(
The samples `fmp train` builds from a database (fmp.torch.TrajectoryDataset wraps it).

TrainingData(db, settings_json, robot): settings_json holds fmp train's settings (the JSON of a
model file's train_settings: seed, batch, scenes_per_batch, val_fraction, max_trajectories,
augment, model.chunk, model.scene_points, model.robot_points ...); the database is read-only.
)doc")
      .def(py::init(
               [](const py::object& db, const std::string& settings_json, const PyRobot& robot) {
                 const policy::TrainSettings s = settingsFrom(db, settings_json);
                 auto out = std::make_unique<PyTrainingData>();
                 out->robot = robot.model;
                 py::gil_scoped_release release;
                 out->data = std::make_unique<policy::TrainingData>(s, *out->robot, true);
                 return out;
               }),
           py::arg("db"), py::arg("settings_json"), py::arg("robot"))
      .def(
          "size",
          [](const PyTrainingData& self, const std::string& split) {
            return self.data->size(policy::parseSplit(split));
          },
          py::arg("split"), "samples of the split (train or val)")
      .def("samples", &samples, py::arg("split"), py::arg("keys"),
           "the samples of `keys` (an index, or (index, scene_yaw, shift)), stacked")
      .def("step_batch", &stepBatch, py::arg("step"),
           "the keys of fmp train's batch at `step`, with their scenes and rotations")
      .def(
          "validation_keys",
          [](const PyTrainingData& self) {
            py::list keys;
            for (const policy::SampleKey& k : self.data->validationKeys()) keys.append(keyTuple(k));
            return keys;
          },
          "the fixed validation samples fmp train scores")
      .def(
          "augmented_key",
          [](const PyTrainingData& self, int64_t index, uint64_t epoch) {
            return keyTuple(self.data->augmentedKey(index, epoch));
          },
          py::arg("index"), py::arg("epoch") = 0,
          "the key of training sample `index` with an augmentation seeded by (seed, index, epoch)")
      .def(
          "robot_points",
          [](const PyTrainingData& self, const DoubleArray& q_array) {
            const int dof = self.robot->dof();
            const Configurations q = configurationsFrom(q_array, dof, "q");
            const py::ssize_t n = static_cast<py::ssize_t>(q.rows.size()),
                              nr = self.data->settings().model.robot_points;
            py::array_t<float> out({n, nr, py::ssize_t{3}});
            float* data = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < n; ++i)
                self.data->robotPoints(q.rows[static_cast<size_t>(i)], data + i * nr * 3);
            }
            if (q.single) return py::array_t<float>(out.attr("reshape")(nr, 3));
            return out;
          },
          py::arg("q"), "the samples' robot cloud float32 [N, Nr, 3] at q[N, dof] (or [Nr, 3])")
      .def_property_readonly("normalization",
                             [](const PyTrainingData& self) {
                               const policy::Normalization& n = self.data->normalization();
                               py::dict d;
                               d["q_mean"] = doubles(n.q_mean);
                               d["q_std"] = doubles(n.q_std);
                               d["dq_mean"] = doubles(n.dq_mean);
                               d["dq_std"] = doubles(n.dq_std);
                               d["max_step_rad"] = n.max_step_rad;
                               return d;
                             })
      .def_property_readonly(
          "settings_json",
          [](const PyTrainingData& self) { return self.data->settings().toJson().dump(); })
      .def_property_readonly(
          "provenance_json",
          [](const PyTrainingData& self) { return self.data->provenance().dump(); })
      .def_property_readonly("hash", [](const PyTrainingData& self) { return self.data->hash(); });
  m.def("_trainer_batch", &trainerBatch, py::arg("db"), py::arg("settings_json"), py::arg("robot"),
        py::arg("step"),
        "the batch fmp train's trainer assembles at `step` (its own code path), normalised");
}

}  // namespace fmp::python
