// Scenes, problems and robots as database rows: the generator's output contract.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fmp/core/geometry.h"
#include "fmp/core/robot_model.h"
#include "fmp/db/database.h"

namespace fmp::generator {

/// One workspace, everything in the robot base frame.
struct Scene {
  std::string family;
  std::vector<Obstacle> obstacles;      ///< what Bullet checks (primitives where possible)
  TriangleMesh mesh;                    ///< the whole scene surface (render, point cloud)
  std::vector<Eigen::Vector3f> points;  ///< scene point cloud
  Eigen::Isometry3d world_T_base{Eigen::Isometry3d::Identity()};  ///< where the robot stood
  nlohmann::json metadata = nlohmann::json::object();  ///< objects, targets, rejection counts
};

/// A start/goal problem.
struct Problem {
  int64_t scene_id{0};
  int64_t robot_id{0};
  std::string family;
  std::string split{"train"};  ///< train | val | heldout
  int64_t seed{0};
  Eigen::VectorXd start;
  Eigen::VectorXd goal;
  Eigen::Isometry3d goal_pose{Eigen::Isometry3d::Identity()};  ///< tool pose, base frame
  std::string target_region;
  std::optional<int64_t> problem_index;
  std::string start_kind;  ///< "neutral", "target:<id>", "imported"
};

/// Obstacles as JSON: [{"name", "kind", size fields, "pose": {"xyz", "quat_wxyz"}}, ...];
/// meshes carry "vertices" and "faces" inline.
nlohmann::json obstaclesToJson(const std::vector<Obstacle>& obstacles);
/// Inverse of obstaclesToJson; throws fmp::Error naming `where` and the element on bad input.
std::vector<Obstacle> obstaclesFromJson(const nlohmann::json& json, const std::string& where);

nlohmann::json poseToJson(const Eigen::Isometry3d& pose);
Eigen::Isometry3d poseFromJson(const nlohmann::json& json, const std::string& where);

/// Inserts a scene row; returns its id. `scene_index` is its position in a generate job.
int64_t insertScene(db::Database& db, int64_t run_id, std::optional<int64_t> spec_id, int64_t seed,
                    std::optional<int64_t> scene_index, const Scene& scene);
/// Reads scene `id`; throws fmp::Error when it does not exist.
Scene loadScene(db::Database& db, int64_t id);

int64_t insertProblem(db::Database& db, int64_t run_id, const Problem& problem);
Problem loadProblem(db::Database& db, int64_t id);

/// The robots row for this model (matched by URDF hash, base and tip), inserted when absent,
/// with the URDF text, the robot config (spheres included) and every mesh file's path and hash.
int64_t ensureRobot(db::Database& db, const RobotModel& robot, int64_t run_id);

/// The robot of a robots row, rebuilt from its stored URDF text and config; mesh files are read
/// from the paths where they were found and must have their stored hashes. Throws fmp::Error
/// naming the row and the file for a missing or changed mesh, and asking for --urdf for a row
/// an older fmp wrote without its URDF whose file is gone or changed.
RobotModel loadStoredRobot(db::Database& db, int64_t robot_id,
                           LinkMeshMode link_meshes = LinkMeshMode::Pieces);

/// The one robot the problems (of suite `suite_id`, else all) were made for; nullopt when none
/// records one. Throws fmp::Error listing the rows when there are several.
std::optional<int64_t> soleRobotId(db::Database& db,
                                   std::optional<int64_t> suite_id = std::nullopt);

}  // namespace fmp::generator
