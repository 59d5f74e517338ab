// What the scene import/export files share (not installed): gltf_export.cpp, moveit_yaml.cpp and
// scene_import.cpp.
#pragma once

#include <Eigen/Geometry>
#include <cctype>
#include <string>

#include "fmp/core/ik.h"
#include "fmp/core/robot_model.h"

namespace fmp::generator::scene_io_detail {

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline const std::string& linkName(const RobotModel& robot, int link) {
  return robot.links()[static_cast<size_t>(link)].name;
}

/// The distinct IK solutions of the tool pose `tip_goal` a MoveIt request asks for
/// (`solveIkChoice`, a fixed seed sequence), the one closest to `start` chosen; a prepared
/// import chooses among them again with the scene's collision test (`rechooseIk`). Throws
/// fmp::Error naming `source` when no solution reaches the pose. Defined in moveit_yaml.cpp.
IkChoice poseGoalConfiguration(const RobotModel& robot, const Eigen::Isometry3d& tip_goal,
                               const Eigen::VectorXd& start, const std::string& source);

}  // namespace fmp::generator::scene_io_detail
