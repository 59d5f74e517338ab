// Training data read straight from a dataset database: expert trajectories, their goals and
// their scenes' point clouds, split by scene (Torch-free).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/policy/train.h"
#include "fmp/policy/training_data.h"
#include "point_sets.h"

namespace fmp::policy {

struct SceneCloud {
  int64_t scene_id{0};
  std::vector<float> points;  ///< config.scene_points x 3, base frame
  Grouping grouping;
};

struct Trajectory {
  int64_t id{0};
  int64_t problem_id{0};
  int scene{0};       ///< index into Dataset::scenes
  Eigen::MatrixXd q;  ///< waypoints x dof
  Eigen::VectorXd goal;
};

struct Dataset {
  std::vector<SceneCloud> scenes;
  std::vector<Trajectory> train, val;
  int max_steps{0};           ///< longest trajectory, in steps (waypoints - 1)
  std::string hash;           ///< identifies the trajectory rows used
  nlohmann::json provenance;  ///< db path, counts, split rule, scene ids
};

/// Reads successful `expert` trajectories. Validation = problems with split `val` when there
/// are any; otherwise a seeded `val_fraction` of the scenes. Never splits a scene.
/// Throws fmp::Error naming the file when there is nothing to train on. `read_only`: opens the
/// database read-only (readers); otherwise read-write, so an older schema migrates.
Dataset loadDataset(const TrainSettings& settings, const ModelConfig& config,
                    bool read_only = false);

Normalization computeNormalization(const std::vector<Trajectory>& train);

/// Target chunk of trajectory `traj` at waypoint t: H x dof increments (raw, not normalised)
/// and the H-entry mask (0 past the end).
void targetChunk(const Trajectory& traj, int t, int chunk, float* x0, float* mask);

}  // namespace fmp::policy
