// The samples fmp train learns from (see fmp/policy/training_data.h).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "fmp/core/error.h"
#include "fmp/core/rng.h"
#include "training_data_impl.h"

namespace fmp::policy {

namespace {

/// The yaw joint's statistics over rotated copies (8 evenly spaced angles per trajectory), so
/// the network's inputs keep unit scale; the increments do not change under the shift.
void augmentNormalization(TrainingData::Impl& d) {
  const int qi = d.yaw->q_index;
  double n = 0, sum = 0, sum2 = 0;
  for (size_t i = 0; i < d.data.train.size(); ++i) {
    const Trajectory& t = d.data.train[i];
    for (int k = 0; k < 8; ++k) {
      const double theta = -M_PI + 2 * M_PI * (k + 0.5) / 8;
      const std::optional<double> shift =
          yawShift(*d.yaw, theta, d.yaw_span[i].first, d.yaw_span[i].second);
      for (Eigen::Index r = 0; r < t.q.rows(); ++r) {
        const double v = t.q(r, qi) + shift.value_or(0.0);
        sum += v;
        sum2 += v * v;
        n += 1;
      }
    }
  }
  d.norm.q_mean[qi] = sum / n;
  d.norm.q_std[qi] =
      std::max(1e-2, std::sqrt(std::max(0.0, sum2 / n - d.norm.q_mean[qi] * d.norm.q_mean[qi])));
}

std::vector<int64_t> sampleOffsets(const std::vector<Trajectory>& trajs) {
  std::vector<int64_t> offset{0};
  for (const Trajectory& t : trajs) offset.push_back(offset.back() + t.q.rows() - 1);
  return offset;
}

}  // namespace

const char* splitName(Split split) { return split == Split::Train ? "train" : "val"; }

Split parseSplit(const std::string& name) {
  if (name == "train") return Split::Train;
  if (name == "val") return Split::Val;
  throw Error("split '" + name + "': expected train or val");
}

std::pair<int, int> TrainingData::Impl::locate(Split split, int64_t index) const {
  const std::vector<int64_t>& offset = split == Split::Train ? train_offset : val_offset;
  if (index < 0 || index >= offset.back())
    throw Error("sample " + std::to_string(index) + " of split " + splitName(split) +
                " is out of range: it has " + std::to_string(offset.back()) + " samples");
  const auto it = std::upper_bound(offset.begin(), offset.end(), index);
  const int traj = static_cast<int>(it - offset.begin()) - 1;
  return {traj, static_cast<int>(index - offset[static_cast<size_t>(traj)])};
}

std::vector<double> TrainingData::Impl::drawYaw(uint64_t seed, std::vector<SampleKey>& keys,
                                                const std::vector<int>& scene_of,
                                                size_t scenes) const {
  Rng rng(seed);
  std::vector<double> scene_yaw(scenes, 0.0);
  for (size_t k = 0; k < scenes; ++k) {
    for (int attempt = 0; attempt < 8; ++attempt) {
      const double theta = M_PI * (2.0 * uniform01(rng) - 1.0);
      bool fits = true;
      std::vector<std::pair<size_t, double>> shifts;
      for (size_t i = 0; i < keys.size() && fits; ++i) {
        if (scene_of[i] != static_cast<int>(k)) continue;
        const auto& span = yaw_span[static_cast<size_t>(locate(Split::Train, keys[i].index).first)];
        const std::optional<double> d = yawShift(*yaw, theta, span.first, span.second);
        if (d)
          shifts.push_back({i, *d});
        else
          fits = false;
      }
      if (!fits) continue;
      scene_yaw[k] = yaw->sign * theta;  // joint +θ about ∓z turns the arm by ±θ
      for (const auto& [i, d] : shifts) {
        keys[i].shift = d;
        keys[i].scene_yaw = scene_yaw[k];
      }
      break;
    }
  }
  return scene_yaw;
}

TrainingData::TrainingData(const TrainSettings& settings, const RobotModel& robot, bool read_only)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.s = settings;
  ModelConfig& config = d.s.model;
  config.dof = robot.dof();
  config.validate();
  d.data = loadDataset(d.s, config, read_only);
  // Rollout length from the data: the longest trajectory's steps, rounded up to a multiple of H.
  if (d.s.auto_rollout)
    config.rollout = ((d.data.max_steps + config.chunk - 1) / config.chunk) * config.chunk;
  config.validate();
  d.norm = computeNormalization(d.data.train);
  if (d.s.augment == "yaw") {
    d.yaw = yawSymmetry(robot);
    for (const Trajectory& t : d.data.train) {
      const auto col = t.q.col(d.yaw->q_index);
      d.yaw_span.push_back({std::min(col.minCoeff(), t.goal[d.yaw->q_index]),
                            std::max(col.maxCoeff(), t.goal[d.yaw->q_index])});
    }
    augmentNormalization(d);
    spdlog::info("augmentation: yaw about the base z axis (joint {} shifted, q_std {:.3f})",
                 d.yaw->q_index, d.norm.q_std[d.yaw->q_index]);
  } else if (d.s.augment != "none") {
    throw Error("fmp train: --augment must be none or yaw, got '" + d.s.augment + "'");
  }
  d.cloud = std::make_unique<RobotCloud>(robot, config);

  // Samples: one per trajectory waypoint that has at least one increment ahead.
  d.train_offset = sampleOffsets(d.data.train);
  d.val_offset = sampleOffsets(d.data.val);
  d.train_by_scene.assign(d.data.scenes.size(), {});
  for (size_t i = 0; i < d.data.train.size(); ++i)
    for (int64_t k = d.train_offset[i]; k < d.train_offset[i + 1]; ++k)
      d.train_by_scene[static_cast<size_t>(d.data.train[i].scene)].push_back(k);
  for (size_t sc = 0; sc < d.train_by_scene.size(); ++sc)
    if (!d.train_by_scene[sc].empty()) d.train_scenes.push_back(static_cast<int>(sc));
  for (int64_t k = 0; k < d.val_offset.back(); ++k) d.val_keys.push_back({k, 0.0, 0.0});
  Rng rng(deriveSeed(d.s.seed, {0x7A1ULL}));
  std::shuffle(d.val_keys.begin(), d.val_keys.end(), rng);
  if (static_cast<int>(d.val_keys.size()) > d.s.val_samples)
    d.val_keys.resize(static_cast<size_t>(d.s.val_samples));
}

TrainingData::~TrainingData() = default;

int64_t TrainingData::size(Split split) const {
  return (split == Split::Train ? impl_->train_offset : impl_->val_offset).back();
}
const TrainSettings& TrainingData::settings() const { return impl_->s; }
const Normalization& TrainingData::normalization() const { return impl_->norm; }
const nlohmann::json& TrainingData::provenance() const { return impl_->data.provenance; }
const std::string& TrainingData::hash() const { return impl_->data.hash; }

int TrainingData::sceneOf(Split split, int64_t index) const {
  return impl_->trajectories(split)[static_cast<size_t>(impl_->locate(split, index).first)].scene;
}

void TrainingData::fill(Split split, const SampleKey& key, float* q, float* goal,
                        float* robot_points, float* target, float* mask) const {
  const Impl& d = *impl_;
  const auto [traj, t] = d.locate(split, key.index);
  const Trajectory& tr = d.trajectories(split)[static_cast<size_t>(traj)];
  Eigen::VectorXd qt = tr.q.row(t).transpose();
  Eigen::VectorXd gt = tr.goal;
  if (key.shift != 0.0) {
    if (!d.yaw)
      throw Error("sample " + std::to_string(key.index) +
                  ": a joint shift needs the yaw augmentation (augment = yaw)");
    qt[d.yaw->q_index] += key.shift;
    gt[d.yaw->q_index] += key.shift;
  }
  for (Eigen::Index j = 0; j < qt.size(); ++j) {
    q[j] = static_cast<float>(qt[j]);
    goal[j] = static_cast<float>(gt[j]);
  }
  d.cloud->pointsAt(qt, robot_points);
  targetChunk(tr, t, d.s.model.chunk, target, mask);
}

void TrainingData::robotPoints(const Eigen::VectorXd& q, float* out) const {
  impl_->cloud->pointsAt(q, out);
}

TrainingSample TrainingData::sample(Split split, const SampleKey& key) const {
  const Impl& d = *impl_;
  const ModelConfig& c = d.s.model;
  const auto [traj, t] = d.locate(split, key.index);
  const Trajectory& tr = d.trajectories(split)[static_cast<size_t>(traj)];
  TrainingSample out;
  out.trajectory_id = tr.id;
  out.problem_id = tr.problem_id;
  out.scene_id = d.data.scenes[static_cast<size_t>(tr.scene)].scene_id;
  out.waypoint = t;
  out.scene_points = d.data.scenes[static_cast<size_t>(tr.scene)].points;
  if (key.scene_yaw != 0.0) rotateAboutZ(out.scene_points.data(), c.scene_points, key.scene_yaw);
  out.q.resize(static_cast<size_t>(c.dof));
  out.goal.resize(out.q.size());
  out.robot_points.resize(static_cast<size_t>(d.cloud->size()) * 3);
  out.target.resize(static_cast<size_t>(c.chunk * c.dof));
  out.mask.resize(static_cast<size_t>(c.chunk));
  fill(split, key, out.q.data(), out.goal.data(), out.robot_points.data(), out.target.data(),
       out.mask.data());
  return out;
}

StepBatch TrainingData::stepBatch(int step) const {
  const Impl& d = *impl_;
  // The step's batch depends only on (seed, step): a resumed run sees the same.
  Rng rng(deriveSeed(d.s.seed, {static_cast<uint64_t>(step)}));
  const int n_sc = std::min<int>(d.s.scenes_per_batch, static_cast<int>(d.train_scenes.size()));
  const int per_scene_target = std::max(1, d.s.batch / n_sc);
  StepBatch b;
  std::vector<int> pool = d.train_scenes;
  for (int k = 0; k < n_sc; ++k) {
    const size_t pick = static_cast<size_t>(rng() % pool.size());
    b.scenes.push_back(pool[pick]);
    pool.erase(pool.begin() + static_cast<long>(pick));
  }
  for (int k = 0; k < n_sc; ++k) {
    const auto& samples = d.train_by_scene[static_cast<size_t>(b.scenes[static_cast<size_t>(k)])];
    const int count =
        k + 1 == n_sc ? d.s.batch - static_cast<int>(b.keys.size()) : per_scene_target;
    for (int i = 0; i < count; ++i) {
      b.keys.push_back({samples[static_cast<size_t>(rng() % samples.size())], 0.0, 0.0});
      b.scene_of.push_back(k);
    }
  }
  if (d.yaw) {
    // Its own stream, so the batches without augmentation stay what they were.
    b.scene_yaw = d.drawYaw(deriveSeed(d.s.seed, {static_cast<uint64_t>(step), 0xA06ULL}), b.keys,
                            b.scene_of, b.scenes.size());
  } else {
    b.scene_yaw.assign(b.scenes.size(), 0.0);
  }
  return b;
}

std::vector<SampleKey> TrainingData::validationKeys() const { return impl_->val_keys; }

SampleKey TrainingData::augmentedKey(int64_t index, uint64_t epoch) const {
  const Impl& d = *impl_;
  std::vector<SampleKey> keys{{index, 0.0, 0.0}};
  d.locate(Split::Train, index);  // range check
  if (d.yaw)
    d.drawYaw(deriveSeed(d.s.seed, {static_cast<uint64_t>(index), epoch, 0xA06ULL}), keys, {0}, 1);
  return keys.front();
}

}  // namespace fmp::policy
