// What the scene import/export files share (not installed): gltf_export.cpp, moveit_yaml.cpp and
// scene_import.cpp.
#pragma once

#include <Eigen/Geometry>
#include <cctype>
#include <string>

#include "fmp/core/robot_model.h"

namespace fmp::generator::scene_io_detail {

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline const std::string& linkName(const RobotModel& robot, int link) {
  return robot.links()[static_cast<size_t>(link)].name;
}

/// A configuration reaching the tool pose `tip_goal` (IK with restarts; attempt 0 starts from
/// `seed`, attempt k > 0 from the k-th of a fixed sequence of random configurations). Throws
/// fmp::Error naming `source` when none does. Defined in moveit_yaml.cpp.
Eigen::VectorXd poseGoalConfiguration(const RobotModel& robot, const Eigen::Isometry3d& tip_goal,
                                      const Eigen::VectorXd& seed, const std::string& source,
                                      int attempt);

}  // namespace fmp::generator::scene_io_detail
