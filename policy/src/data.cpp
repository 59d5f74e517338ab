// Dataset reading and normalisation (see data.h).
#include "data.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/rng.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"

namespace fmp::policy {

namespace {

nlohmann::json vec(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

Eigen::VectorXd vecFrom(const nlohmann::json& j, const std::string& where, const char* key) {
  if (!j.contains(key) || !j[key].is_array())
    throw Error(where + ": normalization." + key + " is missing or not an array");
  const std::vector<double> v = j[key].get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

nlohmann::json Normalization::toJson() const {
  return {{"q_mean", vec(q_mean)},
          {"q_std", vec(q_std)},
          {"dq_mean", vec(dq_mean)},
          {"dq_std", vec(dq_std)},
          {"max_step_rad", max_step_rad}};
}

Normalization Normalization::fromJson(const nlohmann::json& j, const std::string& where) {
  Normalization n;
  n.q_mean = vecFrom(j, where, "q_mean");
  n.q_std = vecFrom(j, where, "q_std");
  n.dq_mean = vecFrom(j, where, "dq_mean");
  n.dq_std = vecFrom(j, where, "dq_std");
  n.max_step_rad = j.value("max_step_rad", 0.0);
  return n;
}

Dataset loadDataset(const TrainSettings& s, const ModelConfig& config, bool read_only) {
  // Read-write migrates an older schema (train writes a models row anyway).
  db::Database db =
      db::Database::open(s.db_path, read_only ? db::OpenMode::ReadOnly : db::OpenMode::ReadWrite);
  db::Statement st = db.prepare(
      "SELECT t.id, t.problem_id, t.waypoints, t.waypoints_shape, p.scene_id, p.goal, "
      "p.goal_shape, p.split "
      "FROM trajectories t JOIN problems p ON p.id = t.problem_id "
      "WHERE t.planner = 'expert' AND t.status = 'success' AND t.waypoints IS NOT NULL "
      "AND p.split IN ('train', 'val') ORDER BY t.id");
  struct Row {
    Trajectory traj;
    int64_t scene_id;
    std::string split;
  };
  std::vector<Row> rows;
  std::string hash_input;
  while (st.step()) {
    Row r;
    r.traj.id = st.columnInt64(0);
    r.traj.problem_id = st.columnInt64(1);
    const std::vector<uint8_t> wp = st.columnBlob(2);
    r.traj.q = db::decodeF64Matrix(wp, st.columnText(3), "trajectories.waypoints");
    r.scene_id = st.columnInt64(4);
    r.traj.goal = db::decodeF64Vector(st.columnBlob(5), st.columnText(6), "problems.goal");
    r.split = st.columnText(7);
    if (r.traj.q.cols() != config.dof || r.traj.q.rows() < 2)
      throw Error(s.db_path + ": trajectory " + std::to_string(r.traj.id) + " has shape [" +
                  std::to_string(r.traj.q.rows()) + "," + std::to_string(r.traj.q.cols()) +
                  "], expected [K>=2," + std::to_string(config.dof) + "]");
    hash_input += std::to_string(r.traj.id) + ":" + std::to_string(r.traj.problem_id) + ":";
    hash_input.append(reinterpret_cast<const char*>(wp.data()), wp.size());
    rows.push_back(std::move(r));
  }
  if (rows.empty())
    throw Error(s.db_path +
                ": no successful expert trajectories of split train/val to train on (run `fmp "
                "expert` first)");

  // Split by scene.
  std::set<int64_t> val_scenes, all_scenes;
  for (const Row& r : rows) {
    all_scenes.insert(r.scene_id);
    if (r.split == "val") val_scenes.insert(r.scene_id);
  }
  std::string split_rule = "problems.split = 'val'";
  if (val_scenes.empty() && all_scenes.size() > 1 && s.val_fraction > 0) {
    split_rule = "seeded " + std::to_string(s.val_fraction) + " of the scenes";
    std::vector<std::pair<uint64_t, int64_t>> keyed;
    for (int64_t id : all_scenes)
      keyed.push_back({deriveSeed(s.seed, {static_cast<uint64_t>(id), 0x5A1ULL}), id});
    std::sort(keyed.begin(), keyed.end());
    const size_t n_val = std::max<size_t>(
        1,
        static_cast<size_t>(std::lround(s.val_fraction * static_cast<double>(all_scenes.size()))));
    for (size_t i = 0; i < n_val && i + 1 < keyed.size(); ++i) val_scenes.insert(keyed[i].second);
  } else if (val_scenes.empty()) {
    split_rule = "none (one scene: validation uses the training scene)";
  }

  Dataset d;
  std::map<int64_t, int> scene_index;
  db::Statement sc = db.prepare("SELECT points, points_shape FROM scenes WHERE id = ?");
  auto sceneOf = [&](int64_t id) {
    auto it = scene_index.find(id);
    if (it != scene_index.end()) return it->second;
    sc.bind(1, id);
    if (!sc.step() || sc.columnIsNull(0))
      throw Error(s.db_path + ": scene " + std::to_string(id) + " has no point cloud");
    SceneCloud cloud;
    cloud.scene_id = id;
    cloud.points =
        resamplePoints(db::decodeF32Points(sc.columnBlob(0), sc.columnText(1), "scenes.points"),
                       config.scene_points);
    cloud.grouping = sceneGrouping(cloud.points, config);
    sc.reset();
    d.scenes.push_back(std::move(cloud));
    return scene_index[id] = static_cast<int>(d.scenes.size() - 1);
  };
  int train_trajs = 0;
  for (Row& r : rows) {
    const bool is_val = val_scenes.count(r.scene_id) > 0;
    if (!is_val && s.max_trajectories > 0 && train_trajs >= s.max_trajectories) continue;
    r.traj.scene = sceneOf(r.scene_id);
    d.max_steps = std::max(d.max_steps, static_cast<int>(r.traj.q.rows()) - 1);
    if (is_val) {
      d.val.push_back(std::move(r.traj));
    } else {
      d.train.push_back(std::move(r.traj));
      ++train_trajs;
    }
  }
  if (d.train.empty())
    throw Error(s.db_path +
                ": every trajectory is in a validation scene; nothing left to train on");
  if (d.val.empty())
    d.val = d.train;  // one scene only: validation reuses it (stated in provenance)
  d.hash = contentHash(hash_input);
  std::vector<int64_t> vs(val_scenes.begin(), val_scenes.end());
  d.provenance = {{"db", s.db_path},
                  {"trajectories", rows.size()},
                  {"train_trajectories", d.train.size()},
                  {"val_trajectories", d.val.size()},
                  {"scenes", d.scenes.size()},
                  {"val_scene_ids", vs},
                  {"split_rule", split_rule},
                  {"max_steps", d.max_steps}};
  spdlog::info("dataset {}: {} train / {} val trajectories from {} scenes (split: {})", s.db_path,
               d.train.size(), d.val.size(), d.scenes.size(), split_rule);
  return d;
}

Normalization computeNormalization(const std::vector<Trajectory>& train) {
  const Eigen::Index dof = train.front().q.cols();
  Eigen::VectorXd qs = Eigen::VectorXd::Zero(dof), qs2 = qs, ds = qs, ds2 = qs;
  double nq = 0, nd = 0, max_step = 0;
  for (const Trajectory& t : train) {
    for (Eigen::Index k = 0; k < t.q.rows(); ++k) {
      qs += t.q.row(k).transpose();
      qs2 += t.q.row(k).transpose().cwiseAbs2();
      nq += 1;
      if (k + 1 < t.q.rows()) {
        const Eigen::VectorXd dq = (t.q.row(k + 1) - t.q.row(k)).transpose();
        ds += dq;
        ds2 += dq.cwiseAbs2();
        nd += 1;
        max_step = std::max(max_step, dq.cwiseAbs().maxCoeff());
      }
    }
  }
  Normalization n;
  n.q_mean = qs / nq;
  n.q_std = (qs2 / nq - n.q_mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt().cwiseMax(1e-2);
  n.dq_mean = ds / nd;
  n.dq_std = (ds2 / nd - n.dq_mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt().cwiseMax(1e-4);
  n.max_step_rad = max_step;
  return n;
}

void targetChunk(const Trajectory& traj, int t, int chunk, float* x0, float* mask) {
  const Eigen::Index dof = traj.q.cols();
  const Eigen::Index last = traj.q.rows() - 1;
  for (int h = 0; h < chunk; ++h) {
    const Eigen::Index k = t + h;
    const bool valid = k < last;
    mask[h] = valid ? 1.0f : 0.0f;
    for (Eigen::Index j = 0; j < dof; ++j)
      x0[h * dof + j] = valid ? static_cast<float>(traj.q(k + 1, j) - traj.q(k, j)) : 0.0f;
  }
}

}  // namespace fmp::policy
