// What TrainingData holds (see fmp/policy/training_data.h); the trainer reads its scenes and
// robot cloud from here (Torch-free).
#pragma once

#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "augment.h"
#include "data.h"
#include "fmp/policy/training_data.h"
#include "point_sets.h"

namespace fmp::policy {

struct TrainingData::Impl {
  TrainSettings s;  ///< s.model completed: dof, rollout from the data
  Dataset data;
  Normalization norm;
  std::unique_ptr<RobotCloud> cloud;
  std::optional<YawSymmetry> yaw;
  std::vector<std::pair<double, double>> yaw_span;  ///< per training trajectory: [min, max]
  /// Per split: first sample index of every trajectory (one entry more than trajectories).
  std::vector<int64_t> train_offset, val_offset;
  std::vector<std::vector<int64_t>> train_by_scene;  ///< sample indices per dataset scene
  std::vector<int> train_scenes;                     ///< scenes that have training samples
  std::vector<SampleKey> val_keys;

  const std::vector<Trajectory>& trajectories(Split split) const {
    return split == Split::Train ? data.train : data.val;
  }
  /// (trajectory, waypoint) of a sample index; throws fmp::Error when out of range.
  std::pair<int, int> locate(Split split, int64_t index) const;
  /// Each of `scenes` scenes' rotation and every key's joint shift (keys[i] in scene
  /// scene_of[i]): a rotation every sample of the scene can take, else none.
  std::vector<double> drawYaw(uint64_t seed, std::vector<SampleKey>& keys,
                              const std::vector<int>& scene_of, size_t scenes) const;
};

}  // namespace fmp::policy
