// What several benchmarks share: the robots they time (fmp's UR5e and the mesh UR5e variants of
// tests/core/mesh_robot.h) and heldout-v1 scenes (scene seed 1).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"
#include "fmp/generator/generate.h"
#include "mesh_robot.h"

namespace fmp::bench {

/// 0: fmp's UR5e (cylinders), 1: the UR5e with STL links and a mesh gripper, 2: the same with
/// a one-piece U gripper (decomposed into convex pieces). Loaded once.
inline const RobotModel& benchRobot(int which) {
  static const RobotModel ur5e =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  if (which == 0) return ur5e;
  static const RobotModel mesh = [] {
    const auto dir = std::filesystem::temp_directory_path() / "fmp_bench_ur5e_mesh_gripper";
    return RobotModel::fromUrdfFile(test::writeUr5eMeshGripper(dir));
  }();
  if (which == 1) return mesh;
  static const RobotModel u_gripper = [] {
    const auto dir = std::filesystem::temp_directory_path() / "fmp_bench_ur5e_u_gripper";
    return RobotModel::fromUrdfFile(test::writeUr5eMeshGripper(dir, 4000, true));
  }();
  return u_gripper;
}

/// The obstacles of heldout-v1 scene `family` (scenes/heldout/<family>.json, scene seed 1).
inline const std::vector<Obstacle>& heldoutScene(const std::string& family) {
  static std::map<std::string, std::vector<Obstacle>> cache;
  auto it = cache.find(family);
  if (it == cache.end()) {
    const auto spec =
        generator::loadSpec(std::string(FMP_SOURCE_DIR) + "/scenes/heldout/" + family + ".json");
    generator::SceneSettings settings;
    settings.points = 64;
    it = cache.emplace(family, generator::assembleScene(spec, 1, settings).scene.obstacles).first;
  }
  return it->second;
}

}  // namespace fmp::bench
