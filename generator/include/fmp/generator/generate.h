// Scene assembly, goal/start sampling and resumable shard jobs (`fmp generate`).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/robot_model.h"
#include "fmp/generator/point_cloud.h"
#include "fmp/generator/scene_store.h"
#include "fmp/generator/spec.h"

namespace fmp::generator {

/// A target region instantiated in a scene (base frame).
struct TargetRegion {
  std::string id;
  const TargetSpec* spec{nullptr};
  Eigen::Isometry3d base_T_surface{Eigen::Isometry3d::Identity()};
  Eigen::Vector2d size_m{Eigen::Vector2d::Zero()};
  double headroom_m{1e9};
  Eigen::Vector3d into_base{Eigen::Vector3d::UnitX()};  ///< the object's +x (into shelves)
};

/// Rejection counts by reason ("placement:<object>:collision", "goal:<target>:ik_failed", ...).
using Rejections = std::map<std::string, int>;

/// `fmp generate`'s depth camera: at kDefaultCameraEye (m, base frame) looking at
/// kDefaultCameraTarget.
inline const Eigen::Vector3d kDefaultCameraEye{1.2, 0.0, 1.0};
inline const Eigen::Vector3d kDefaultCameraTarget{0.5, 0.0, 0.0};

struct SceneSettings {
  int points{4096};
  std::string cloud{"surface"};  ///< "surface" (area-weighted) or "camera" (one depth view)
  /// Used for "camera"; pose in the robot base frame.
  DepthCamera camera = [] {
    DepthCamera c;
    c.base_T_camera = lookAt(kDefaultCameraEye, kDefaultCameraTarget);
    return c;
  }();
  int placement_tries{200};             ///< per object copy
  double base_clearance_m{0.2};         ///< radius around the base axis kept free of objects
  int max_triangles_per_object{20000};  ///< bound on each object's mesh
};

/// A sampled scene and its target regions.
struct AssembledScene {
  Scene scene;
  std::vector<TargetRegion> targets;
  Rejections rejections;
};

/// An object of a sampled scene found no free place (a crowded sample, not a broken spec):
/// `generate` then tries the scene's next sub-seed.
struct PlacementError : Error {
  using Error::Error;
};

/// Samples one scene of the spec. Deterministic given `seed`. Throws PlacementError naming the
/// spec, object and rejection counts when an object cannot be placed.
AssembledScene assembleScene(const Spec& spec, uint64_t seed, const SceneSettings& settings);

struct ProblemSettings {
  int count{10};
  int tries_per_problem{100};
  double check_resolution_rad{0.01};  ///< straight-line triviality check step
};

/// The neutral start (and IK seed) of `spec`'s problems for `robot`, moved into its limits:
/// the spec's `problems.neutral_q` when it gives one, else the robot config's named state
/// `ready` (else `home`, an SRDF's group states), else kUr5eNeutralQ for a 6-joint robot,
/// else all zeros moved into the limits (RobotModel::neutralConfiguration). Throws fmp::Error
/// naming the spec, the field and both sizes when the spec's neutral_q does not have the
/// robot's joint count.
Eigen::VectorXd neutralStart(const Spec& spec, const RobotModel& robot);

/// Samples start/goal problems in an assembled scene (robot, scene ids and split left for the
/// caller). Goals: poses in target regions, IK with restarts, free of collision with the spec's
/// clearance. Starts: the neutral pose (neutralStart) or another target's goal. Rejections are
/// counted. With `screen` (a conservative checker such as the sphere model), a configuration or
/// segment the screen calls free is accepted without Bullet and everything else goes to Bullet, so
/// the problems are exactly those of Bullet alone, found faster. The screen's scene is set here.
std::vector<Problem> sampleProblems(const Spec& spec, const AssembledScene& scene,
                                    const RobotModel& robot, CollisionWorld& world, uint64_t seed,
                                    const ProblemSettings& settings, Rejections& rejections,
                                    CollisionChecker* screen = nullptr);

/// The tool pose a target orientation rule gives at `point_base`.
Eigen::Isometry3d targetPose(const TargetRegion& region, const Eigen::Vector3d& point_base,
                             Rng& rng);

struct GenerateSettings {
  std::string spec_path;
  std::string out;
  int scenes{10};
  int problems_per_scene{10};
  uint64_t seed{1};
  std::string split{"train"};
  SceneSettings scene;
  ProblemSettings problems;
  int scene_retries{5};  ///< new sub-seeds for a scene that yields no problem
  /// A barren scene (no valid problem in any of its samples) is skipped and the job goes on;
  /// false: it ends the job with fmp::Error (how held-out suites were made before, kept so
  /// their documented seeds still make the same suites).
  bool skip_barren_scenes{true};

  /// The one list of the settings that shape the shard's rows: stored with the run
  /// (runs.settings_json), hashed (settings_hash) and compared on resume
  /// (fmp/core/settings_fields.h). The spec, robot and output file are the job, not settings;
  /// `scenes` only says how far the job goes.
  template <class Self, class Visit>
  static void fields(Self& s, Visit&& visit) {
    visit("/problems_per_scene", s.problems_per_scene);
    visit("/seed", s.seed);
    visit("/split", s.split);
    visit("/points", s.scene.points);
    visit("/cloud", s.scene.cloud);
    visit("/camera/base_T_camera", s.scene.camera.base_T_camera);
    visit("/camera/width", s.scene.camera.width);
    visit("/camera/height", s.scene.camera.height);
    visit("/camera/horizontal_fov_deg", s.scene.camera.horizontal_fov_deg);
    visit("/camera/max_range_m", s.scene.camera.max_range_m);
    visit("/camera/noise_std_m", s.scene.camera.noise_std_m);
    visit("/placement_tries", s.scene.placement_tries);
    visit("/base_clearance_m", s.scene.base_clearance_m);
    visit("/max_triangles_per_object", s.scene.max_triangles_per_object);
    visit("/tries_per_problem", s.problems.tries_per_problem);
    visit("/check_resolution_rad", s.problems.check_resolution_rad);
    visit("/scene_retries", s.scene_retries);
    visit("/skip_barren_scenes", s.skip_barren_scenes);
  }
};

/// How many barren scenes (no valid problem in any of their scene_retries + 1 samples) a shard
/// skips before it decides the spec itself is at fault: from this many on, once they outnumber
/// the scenes written, the job stops with the last one's reasons.
constexpr int kBarrenScenesTolerated = 3;

struct GenerateReport {
  int scenes_written{0};
  int scenes_skipped{0};  ///< already in the shard (resumed)
  int problems_written{0};
  /// Scenes skipped because none of their samples gave a valid problem (not stored; a rerun
  /// tries them again and skips them again).
  int scenes_barren{0};
  double seconds{0.0};
  Rejections rejections;
  int64_t run_id{0};
};

/// Progress callback: (scenes done, scenes total, problems written so far).
using Progress = std::function<void(int, int, int)>;

/// Fills `settings.out` with scenes and problems of the spec: one transaction per scene (a kill
/// loses at most the scene in progress), resumable (scenes already present are skipped),
/// deterministic (same arguments, same rows). A barren scene is skipped with a warning and the
/// job goes on (GenerateSettings::skip_barren_scenes); it throws fmp::Error naming the scene and
/// its rejections when barren scenes reach kBarrenScenesTolerated and outnumber the written
/// ones, or when no scene yields at all.
/// Refuses train/val data from a held-out spec and held-out data from a training spec.
GenerateReport generateShard(const GenerateSettings& settings, const RobotModel& robot,
                             const Progress& progress = nullptr);

}  // namespace fmp::generator
