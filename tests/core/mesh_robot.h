// Mesh robots written through assimp, for the sphere-model tests, benchmarks and the MoveIt-format figures.
#pragma once

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "fmp/core/mesh_io.h"
#include "fmp/core/rng.h"
#include "fmp/core/robot_model.h"
#include "fmp/core/self_collision.h"
#include "fmp/core/tessellate.h"

namespace fmp::test {

/// A noisy 24-gon tessellation of a shape: a genuine mesh (not a primitive) of about its size.
inline TriangleMesh noisyMesh(const Shape& shape, uint64_t seed, double noise_m = 0.002) {
  TriangleMesh m = tessellate(shape, 24);
  Rng rng(seed);
  for (Eigen::Vector3d& v : m.vertices) {
    v += noise_m * Eigen::Vector3d(uniform01(rng) - 0.5, uniform01(rng) - 0.5, uniform01(rng) - 0.5);
  }
  return m;
}

/// fmp's UR5e with every collision cylinder replaced by an STL mesh of it, plus a parallel
/// gripper (palm and two fingers, STL meshes) on tool0; its self-collision pairs are found by
/// the sampling pass and stored in `ur5e_mesh_gripper.fmp.json`. Returns the URDF path.
inline std::string writeUr5eMeshGripper(const std::filesystem::path& dir, int self_samples = 4000) {
  std::filesystem::create_directories(dir);
  std::ifstream in(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string urdf = ss.str();
  const std::regex cylinder(R"re(<cylinder radius="([0-9.]+)" length="([0-9.]+)"/>)re");
  std::string out;
  int k = 0;
  auto begin = std::sregex_iterator(urdf.begin(), urdf.end(), cylinder);
  size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it, ++k) {
    const std::smatch& m = *it;
    const std::string file = "part_" + std::to_string(k) + ".stl";
    saveMesh(noisyMesh(Cylinder{std::stod(m[1].str()), std::stod(m[2].str())}, static_cast<uint64_t>(k)), (dir / file).string(), "stlb");
    out += urdf.substr(last, static_cast<size_t>(m.position(0)) - last) + "<mesh filename=\"" + file + "\"/>";
    last = static_cast<size_t>(m.position(0) + m.length(0));
  }
  out += urdf.substr(last);
  saveMesh(noisyMesh(Box{Eigen::Vector3d(0.09, 0.04, 0.05)}, 101), (dir / "palm.stl").string(), "stlb");
  saveMesh(noisyMesh(Box{Eigen::Vector3d(0.014, 0.02, 0.055)}, 102, 0.001), (dir / "finger.stl").string(), "stlb");
  const std::string gripper = R"(
  <link name="gripper_palm"><collision><origin xyz="0 0 0.025"/><geometry><mesh filename="palm.stl"/></geometry></collision></link>
  <link name="finger_left"><collision><origin xyz="0 0 0.0275"/><geometry><mesh filename="finger.stl"/></geometry></collision></link>
  <link name="finger_right"><collision><origin xyz="0 0 0.0275"/><geometry><mesh filename="finger.stl"/></geometry></collision></link>
  <joint name="tool0_palm" type="fixed"><parent link="tool0"/><child link="gripper_palm"/></joint>
  <joint name="palm_left" type="fixed"><parent link="gripper_palm"/><child link="finger_left"/><origin xyz="0.03 0 0.05"/></joint>
  <joint name="palm_right" type="fixed"><parent link="gripper_palm"/><child link="finger_right"/><origin xyz="-0.03 0 0.05"/></joint>
</robot>)";
  out = std::regex_replace(out, std::regex(R"(</robot>\s*$)"), gripper);
  out = std::regex_replace(out, std::regex(R"re(<robot name="[^"]*")re"), "<robot name=\"ur5e_mesh_gripper\"");
  const std::string path = (dir / "ur5e_mesh_gripper.urdf").string();
  std::ofstream(path) << out;
  RobotModel robot = RobotModel::fromUrdfFile(path);
  SelfCollisionSettings settings;
  settings.samples = self_samples;
  robot.setDisabledPairs(computeDisabledPairs(robot, settings).disabled);
  robot.saveConfig((dir / "ur5e_mesh_gripper.fmp.json").string());
  return path;
}

}  // namespace fmp::test
