// Training data read straight from a dataset database: expert trajectories, their goals and
// their scenes' point clouds, split by scene (Torch-free).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/policy/train.h"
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

/// Per-joint statistics of the training split, saved with the model.
struct Normalization {
  Eigen::VectorXd q_mean, q_std;    ///< configurations (inputs q_t, q_goal)
  Eigen::VectorXd dq_mean, dq_std;  ///< increments (the flow's data space)
  double max_step_rad{0.0};         ///< largest |dq| seen (the dataset's step bound)

  nlohmann::json toJson() const;
  static Normalization fromJson(const nlohmann::json& json, const std::string& where);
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
/// Throws fmp::Error naming the file when there is nothing to train on.
Dataset loadDataset(const TrainSettings& settings, const ModelConfig& config);

Normalization computeNormalization(const std::vector<Trajectory>& train);

/// Target chunk of trajectory `traj` at waypoint t: H x dof increments (raw, not normalised)
/// and the H-entry mask (0 past the end).
void targetChunk(const Trajectory& traj, int t, int chunk, float* x0, float* mask);

}  // namespace fmp::policy
