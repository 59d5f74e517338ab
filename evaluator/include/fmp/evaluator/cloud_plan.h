// Planning on a sensor's point cloud: read it (.npy, .ply), remove the robot's own points, turn
// the rest into box obstacles, then sample, select and complete a Flow Motion Policy path.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/core/geometry.h"
#include "fmp/core/path_metrics.h"
#include "fmp/core/robot_model.h"
#include "fmp/evaluator/best_of_n.h"
#include "fmp/policy/policy.h"

namespace fmp::evaluator {

/// Most points `readPointCloud` accepts from one file.
constexpr int64_t kMaxCloudPoints = 10'000'000;
/// Most box obstacles `cloudObstacles` makes (the sphere screen tests every box in reach).
constexpr int64_t kMaxCloudObstacles = 20'000;
/// Default inflation (m) of the robot's spheres when its own points are removed.
constexpr double kDefaultSelfFilterMargin_m = 0.02;
/// Default voxel edge (m) of the cloud's obstacles.
constexpr double kDefaultCloudVoxel_m = 0.02;

/// Reads a point cloud (metres, in the robot base frame) from `path`:
/// - `.npy`: float32 or float64, shape [P, 3], C order, little endian (format 1.0, 2.0, 3.0);
/// - `.ply`: ascii or binary_little_endian; the `vertex` element's float/double x, y, z (its
///   other properties, list properties and other elements are skipped by their declared types).
/// Throws fmp::Error naming the file and what is wrong (dtype, shape, fortran order, a header
/// line, a field, a truncated body) and when the file holds more than kMaxCloudPoints points.
std::vector<Eigen::Vector3f> readPointCloud(const std::string& path);

/// What the self-filter kept.
struct SelfFilterResult {
  std::vector<Eigen::Vector3f> kept;  ///< the points outside every inflated sphere, in order
  int64_t points_in{0};
  int64_t points_removed{0};  ///< within a sphere of the robot's sphere model + margin
  int64_t points_invalid{0};  ///< not finite (a depth camera's holes), dropped as well
};

/// Removes the robot's own points from `points` (base frame, m): every point within
/// `margin_m` of a sphere of `robotSpheres(robot)` posed at `q` (forward kinematics). The
/// sphere model is conservative (it covers the links), so the margin only has to absorb the
/// sensor's noise and calibration error. Throws fmp::Error for a negative or non-finite margin
/// and for `q` of the wrong size or outside the limits (naming the joint).
SelfFilterResult removeRobotPoints(const RobotModel& robot, const Eigen::VectorXd& q,
                                   const std::vector<Eigen::Vector3f>& points,
                                   double margin_m = kDefaultSelfFilterMargin_m);

/// The cloud as obstacles for the collision checkers.
struct CloudObstacles {
  /// Axis-aligned boxes: the occupied voxels of a grid anchored at the base origin, each run of
  /// occupied voxels along x merged into one box.
  std::vector<Obstacle> boxes;
  int64_t voxels{0};  ///< occupied voxels
};

/// Occupied voxels of edge `voxel_m` as boxes (non-finite points are skipped). Throws fmp::Error
/// for a voxel that is not finite and > 0, and when the runs exceed kMaxCloudObstacles (the
/// message names the count, the cap and asks for a larger voxel).
CloudObstacles cloudObstacles(const std::vector<Eigen::Vector3f>& points,
                              double voxel_m = kDefaultCloudVoxel_m);

/// How `planOnCloud` plans.
struct CloudPlanSettings {
  double margin_m{kDefaultSelfFilterMargin_m};  ///< self-filter inflation of the spheres
  double voxel_m{kDefaultCloudVoxel_m};         ///< obstacle voxel edge
  policy::SampleSettings sample;                ///< N, flow steps, seed, noise scale, T
  BestOfNSettings best_of_n;                    ///< fmp eval's rule (first valid, 1 cm, 5 cm/15°)
  double motion_resolution_rad{0.01};           ///< goal completion: Bullet's segment check step
  /// Goal completion's interpolation step when the model records none (rad).
  double max_step_rad{0.05};

  template <class Self, class Visit>
  static void fields(Self& s, Visit&& visit) {
    visit("/margin_m", s.margin_m);
    visit("/voxel_m", s.voxel_m);
    visit("/candidates", s.sample.candidates);
    visit("/flow_steps", s.sample.flow_steps);
    visit("/denoise_steps", s.sample.denoise_steps);
    visit("/rollout_steps", s.sample.rollout_steps);
    visit("/seed", s.sample.seed);
    visit("/noise_scale", s.sample.noise_scale);
    visit("/safety_distance_m", s.best_of_n.safety_distance_m);
    visit("/goal_position_m", s.best_of_n.goal.position_m);
    visit("/goal_angle_rad", s.best_of_n.goal.angle_rad);
    visit("/motion_resolution_rad", s.motion_resolution_rad);
    visit("/max_step_rad", s.max_step_rad);
  }
  nlohmann::json toJson() const;
};

/// Where the time of one `planOnCloud` went (seconds).
struct CloudPlanTimes {
  double filter_s{0.0};     ///< self-filter
  double obstacles_s{0.0};  ///< voxels to boxes, the checkers' scene
  double sample_s{0.0};     ///< the policy's N candidates
  double select_s{0.0};     ///< best-of-N on the sphere screen (Bullet confirms)
  double complete_s{0.0};   ///< goal completion (Bullet)
  double total_s{0.0};
};

struct CloudPlanResult {
  /// The chosen candidate (truncated at its goal waypoint), completed to the goal at the
  /// dataset step when satisfied; starts at the start. Empty only when the policy gave none.
  JointPath path;
  bool satisfied{false};  ///< the chosen candidate reaches the goal pose with no costly waypoint
  int chosen{-1};         ///< candidate index
  int candidates{0};      ///< candidates drawn
  /// completeToGoal's answer ("joined", "at_goal", "segment_in_collision"); "" when not
  /// satisfied (an unsatisfied path is not completed).
  std::string goal_completion;
  double step_rad{0.0};  ///< the completion's interpolation step (the model's maxStepRad())
  int64_t points_in{0};
  int64_t points_removed{0};
  int64_t points_invalid{0};
  int64_t points_kept{0};
  int64_t voxels{0};
  int64_t obstacles{0};  ///< boxes
  CloudPlanTimes times;
};

/// Plans from `start` to `goal` (rad) in the scene `cloud` shows (base frame, m): removes the
/// robot's points at `start`, gives the rest to the policy as its scene cloud, samples N
/// candidates, selects one with `selectBestOfN` on the sphere screen holding the cloud's boxes
/// (goal pose: forward kinematics of `goal`), and, when that one is satisfied, completes it to
/// the goal as fmp eval does (`completeToGoal` at the model's maxStepRad()). Throws fmp::Error
/// naming "start" or "goal" for a configuration of the wrong size or outside the limits, for
/// invalid settings, and when no point is left after the self-filter.
CloudPlanResult planOnCloud(const policy::FlowPolicy& policy, const RobotModel& robot,
                            const std::vector<Eigen::Vector3f>& cloud, const Eigen::VectorXd& start,
                            const Eigen::VectorXd& goal, const CloudPlanSettings& settings = {});

/// The result as JSON: path, satisfied, chosen, counts, goal completion, times; with `settings`
/// and `model_hash` beside it.
nlohmann::json cloudPlanToJson(const CloudPlanResult& result, const CloudPlanSettings& settings,
                               const std::string& model_hash);

/// Writes the result to `path`: `.json` (cloudPlanToJson) or `.csv` (a header of the robot's
/// joint names, then one row per waypoint, rad). Throws fmp::Error naming the file for another
/// extension or a failed write.
void writeCloudPlan(const std::string& path, const RobotModel& robot, const CloudPlanResult& result,
                    const CloudPlanSettings& settings, const std::string& model_hash);

}  // namespace fmp::evaluator
