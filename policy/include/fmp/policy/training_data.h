// The samples `fmp train` learns from, Torch-free: one per expert-trajectory waypoint that has
// an increment ahead, built as the trainer builds them (robot cloud by forward kinematics, the
// target chunk, the yaw augmentation). The trainer draws its batches here, and so does Python's
// fmp.torch.TrajectoryDataset: both see the same samples for the same settings and seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"
#include "fmp/policy/train.h"

namespace fmp::policy {

/// Per-joint statistics of the training split, saved with the model.
struct Normalization {
  Eigen::VectorXd q_mean, q_std;    ///< configurations (inputs q_t, q_goal)
  Eigen::VectorXd dq_mean, dq_std;  ///< increments (the flow's data space)
  double max_step_rad{0.0};         ///< largest |dq| seen (the dataset's step bound)

  nlohmann::json toJson() const;
  static Normalization fromJson(const nlohmann::json& json, const std::string& where);
};

enum class Split { Train, Val };

/// "train" or "val"; parseSplit throws fmp::Error naming the value otherwise.
const char* splitName(Split split);
Split parseSplit(const std::string& name);

/// Which sample, and how it is augmented.
struct SampleKey {
  int64_t index{0};       ///< 0..size(split)-1: trajectories in id order, their waypoints in order
  double scene_yaw{0.0};  ///< rotation of the scene cloud about the base z axis (rad)
  double shift{0.0};      ///< added to the yaw joint of q and of the goal (rad)
};

/// One sample in physical units; the network gets it through normalization().
struct TrainingSample {
  int64_t trajectory_id{0}, problem_id{0}, scene_id{0};
  int waypoint{0};                  ///< t: q is the trajectory's waypoint t
  std::vector<float> scene_points;  ///< config.scene_points x 3 (m, base frame, turned)
  std::vector<float> robot_points;  ///< config.robot_points x 3 (m, base frame) at q
  std::vector<float> q, goal;       ///< dof (rad)
  std::vector<float> target;  ///< chunk x dof increments q_{t+h+1} − q_{t+h}, 0 past the end
  std::vector<float> mask;    ///< chunk: 1 where the increment exists
};

/// One training step's batch: its samples, drawn from a few scenes.
struct StepBatch {
  std::vector<SampleKey> keys;
  std::vector<int> scene_of;      ///< per key: index into `scenes`
  std::vector<int> scenes;        ///< dataset scene indices
  std::vector<double> scene_yaw;  ///< per scene: its rotation (0 without augmentation)
};

/// The training data of one database and one set of TrainSettings (db_path, seed, batch,
/// scenes_per_batch, val_fraction, max_trajectories, augment, auto_rollout and the model's
/// chunk, rollout, scene_points and robot_points matter).
class TrainingData {
 public:
  /// Reads the database: read-write lets an older schema migrate (fmp train writes to it
  /// anyway); read-only for readers. Throws fmp::Error naming the file when there is nothing to
  /// train on, and naming the robot and joint when `augment` is "yaw" and the robot has no yaw
  /// symmetry.
  TrainingData(const TrainSettings& settings, const RobotModel& robot, bool read_only = false);
  ~TrainingData();
  TrainingData(const TrainingData&) = delete;
  TrainingData& operator=(const TrainingData&) = delete;

  int64_t size(Split split) const;
  /// The settings with the model config completed (dof, and rollout from the data).
  const TrainSettings& settings() const;
  const Normalization& normalization() const;
  /// Where the data came from: db, counts, split rule, scene ids (stored with a model).
  const nlohmann::json& provenance() const;
  const std::string& hash() const;  ///< identifies the trajectory rows used

  /// The sample of `key`. Throws fmp::Error naming the index and the size when out of range.
  TrainingSample sample(Split split, const SampleKey& key) const;
  /// Writes the sample's arrays into caller buffers (q and goal dof, robot points, target
  /// chunk x dof, mask chunk); what sample() and the trainer's batches are made of.
  void fill(Split split, const SampleKey& key, float* q, float* goal, float* robot_points,
            float* target, float* mask) const;

  /// The batch `fmp train` trains on at `step` (it depends only on the seed and the step).
  StepBatch stepBatch(int step) const;
  /// The fixed validation samples `fmp train` scores (val_samples of them, unaugmented).
  std::vector<SampleKey> validationKeys() const;
  /// A sample's key with an augmentation drawn for it alone, seeded by (seed, index, epoch):
  /// without augmentation, the plain key. For map-style readers that draw one sample at a time.
  SampleKey augmentedKey(int64_t index, uint64_t epoch) const;

  /// The robot cloud at configuration q (config.robot_points x 3 floats, base frame) into
  /// `out`: the points the samples' robot_points are made of, for rolling a policy out.
  void robotPoints(const Eigen::VectorXd& q, float* out) const;

  /// The dataset scene of a key (index into the trainer's scene list).
  int sceneOf(Split split, int64_t index) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// A float array and its shape.
struct FloatArray {
  std::vector<float> values;
  std::vector<int64_t> shape;
};

/// The batch the trainer itself assembles at `step` (its own code path, through Torch), as the
/// network gets it: q, goal [B, dof] and target [B, chunk*dof] normalised, mask [B, chunk*dof],
/// robot_points [B, Nr, 3], scene_points [B, Ns, 3] (each sample's scene, turned). For checking
/// other front ends' samples (fmp.torch) against the trainer's.
std::map<std::string, FloatArray> trainerBatch(const TrainSettings& settings,
                                               const RobotModel& robot, int step);

}  // namespace fmp::policy
