// `fmp view`: a static browser page (three.js, no server, no network) of a scene, a problem, stored
// trajectories and an eval task's planners with their best-of-N candidate fans.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fmp::evaluator {

/// What to show. Exactly one of scene_id, problem_id, trajectory_id and task is set (> 0).
struct ViewOptions {
  std::string db_path;  ///< scenes, problems and trajectories (a shard, a suite or a results file)
                        ///< (with `task`, the results file is read for all of them)
  int64_t scene_id{0};  ///< the scene alone
  int64_t problem_id{
      0};  ///< the problem's start and goal, with the trajectories stored for it (the first 8)
  int64_t trajectory_id{0};  ///< one stored trajectory
  std::string results_path;  ///< eval results (with task); "" = db_path
  int64_t task{0};  ///< an eval task (its problem id): each planner's path, and the candidate fan
  std::vector<std::string> planners;  ///< eval run labels to show; empty = every table-study run
  std::string model;  ///< the model that re-draws the fan; "" = the one the eval run recorded
  bool points{true};  ///< the scene point cloud (the page can hide it)
  bool fans{true};    ///< re-draw the fan of the first fmp-N run with N >= 2
  double frame_step_rad{0.03};  ///< animation frames: the largest joint step between two frames
  std::string urdf;             ///< the robot; "" = the one the database stores for the problem
  std::string assets_dir;       ///< the viewer's files (index.html, *.js, node_modules/three); "" =
                                ///< viewerAssetsDir()
  std::string out_dir;
};

/// What `writeView` wrote.
struct ViewSummary {
  std::string index_path;   ///< <out_dir>/index.html
  uintmax_t bytes{0};       ///< all files written
  int motions{0};           ///< trajectories drawn
  int candidates{0};        ///< candidates in the fan (0: none)
  std::string fan_planner;  ///< the eval run whose fan it is
  /// The re-drawn chosen candidate equals the stored path up to its goal waypoint (the fan is
  /// the one the run selected from); null when there is no stored path to compare with.
  nlohmann::json chosen_matches;
  std::vector<std::string> notes;  ///< what was left out and why (shown on the page too)
};

/// The viewer's files: $FMP_VIEWER_DIR, else the source tree's viewer/ (compiled in).
std::string viewerAssetsDir();

/// The page's data (what `<out_dir>/data.js` assigns to `window.FMP_VIEW`): meshes, per-frame link
/// poses (the page does no kinematics), end-effector traces and verdicts. Throws fmp::Error
/// naming the file, id and what is wrong (unknown id, a task without eval rows, a robot whose
/// joint count differs from the problem's).
nlohmann::json buildViewData(const ViewOptions& options, ViewSummary* summary = nullptr);

/// Writes index.html, data.js, view.js, loader.js and three.min.js into `out_dir` (created).
/// Throws fmp::Error when the viewer's files are missing (run scripts/setup.sh: npm installs
/// three.js) or the folder cannot be written.
ViewSummary writeView(const ViewOptions& options);

}  // namespace fmp::evaluator
