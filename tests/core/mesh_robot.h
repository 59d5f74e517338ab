// Mesh robots written through assimp, for the sphere-model tests, benchmarks and the MoveIt-format
// figures.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <tuple>

#include "fmp/core/error.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/rng.h"
#include "fmp/core/robot_model.h"
#include "fmp/core/self_collision.h"
#include "fmp/core/tessellate.h"

namespace fmp::test {

/// Each triangle split into n² (n segments per edge), shared edge points shared: an indexed
/// mesh of the same shape with n² times the triangles, as vendors' fine meshes are.
inline TriangleMesh subdivided(const TriangleMesh& m, int n) {
  TriangleMesh out = m;
  std::map<std::tuple<int, int, int>, int> edge_points;
  auto edgePoint = [&](int a, int b, int i) {  // point i of n along a -> b
    if (i == 0) return a;
    if (i == n) return b;
    const int lo = std::min(a, b), hi = std::max(a, b), k = a < b ? i : n - i;
    const auto [it, added] =
        edge_points.emplace(std::make_tuple(lo, hi, k), static_cast<int>(out.vertices.size()));
    if (added) {
      const Eigen::Vector3d& p = m.vertices[static_cast<size_t>(lo)];
      const Eigen::Vector3d& q = m.vertices[static_cast<size_t>(hi)];
      out.vertices.push_back(p + (q - p) * (static_cast<double>(k) / n));
    }
    return it->second;
  };
  out.faces.clear();
  for (const Eigen::Vector3i& f : m.faces) {
    // Grid point (i, j): a + i/n (b - a) + j/n (c - a), i + j <= n.
    std::vector<std::vector<int>> g(static_cast<size_t>(n + 1));
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        int v;
        if (j == 0) {
          v = edgePoint(f[0], f[1], i);
        } else if (i == 0) {
          v = edgePoint(f[0], f[2], j);
        } else if (i + j == n) {
          v = edgePoint(f[2], f[1], i);
        } else {
          const Eigen::Vector3d& a = m.vertices[static_cast<size_t>(f[0])];
          v = static_cast<int>(out.vertices.size());
          out.vertices.push_back(a + (m.vertices[static_cast<size_t>(f[1])] - a) * i / n +
                                 (m.vertices[static_cast<size_t>(f[2])] - a) * j / n);
        }
        g[static_cast<size_t>(i)].push_back(v);
      }
    }
    auto at = [&](int i, int j) { return g[static_cast<size_t>(i)][static_cast<size_t>(j)]; };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; i + j < n; ++j) {
        out.faces.emplace_back(at(i, j), at(i + 1, j), at(i, j + 1));
        if (i + j + 1 < n) out.faces.emplace_back(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
      }
    }
  }
  return out;
}

/// The mesh subdivided until it has at least `min_triangles` triangles (unchanged for 0).
inline TriangleMesh withAtLeast(const TriangleMesh& m, int min_triangles) {
  const double ratio = static_cast<double>(min_triangles) / static_cast<double>(m.faces.size());
  return ratio > 1 ? subdivided(m, static_cast<int>(std::ceil(std::sqrt(ratio)))) : m;
}

/// A noisy 24-gon tessellation of a shape: a genuine mesh (not a primitive) of about its size.
inline TriangleMesh noisyMesh(const Shape& shape, uint64_t seed, double noise_m = 0.002) {
  TriangleMesh m = tessellate(shape, 24);
  Rng rng(seed);
  for (Eigen::Vector3d& v : m.vertices) {
    v +=
        noise_m * Eigen::Vector3d(uniform01(rng) - 0.5, uniform01(rng) - 0.5, uniform01(rng) - 0.5);
  }
  return m;
}

/// A closed U-shaped prism, outward faces: a palm of `base_m` thickness across x in
/// [-width/2, width/2] at z in [0, base], and two fingers of `finger_m` thickness rising to
/// z = height at both ends; `depth_m` along y. The gap between the fingers is open towards +z.
inline TriangleMesh uShapeMesh(double width_m = 0.09, double depth_m = 0.04, double height_m = 0.08,
                               double base_m = 0.02, double finger_m = 0.015) {
  const double w = width_m / 2, t = finger_m, b = base_m, h = height_m;
  // The U outline in (x, z), counter-clockwise, with the points where the fingers meet the palm.
  const std::vector<Eigen::Vector2d> p = {{-w, 0},    {w, 0},      {w, b},      {w, h},  {w - t, h},
                                          {w - t, b}, {-w + t, b}, {-w + t, h}, {-w, h}, {-w, b}};
  const std::vector<Eigen::Vector3i> caps = {{0, 1, 2}, {0, 2, 5}, {0, 5, 6}, {0, 6, 9},
                                             {5, 2, 3}, {5, 3, 4}, {9, 6, 7}, {9, 7, 8}};
  TriangleMesh m;
  const int n = static_cast<int>(p.size());
  for (double y : {-depth_m / 2, depth_m / 2}) {
    for (const Eigen::Vector2d& q : p) m.vertices.emplace_back(q.x(), y, q.y());
  }
  // Counter-clockwise in (x, z) faces -y: the y = -depth/2 cap as it is, the other reversed.
  for (const Eigen::Vector3i& c : caps) {
    m.faces.push_back(c);
    m.faces.emplace_back(c[0] + n, c[2] + n, c[1] + n);
  }
  for (int i = 0; i < n; ++i) {
    const int a = i, b2 = (i + 1) % n;
    m.faces.emplace_back(a, b2 + n, b2);
    m.faces.emplace_back(a, a + n, b2 + n);
  }
  return m;
}

/// fmp's UR5e with every collision cylinder replaced by an STL mesh of it, plus a parallel
/// gripper (palm and two fingers, STL meshes) on tool0; its self-collision pairs are found by
/// the sampling pass and stored in `ur5e_mesh_gripper.fmp.json`. Returns the URDF path.
/// With `one_piece_gripper`, the gripper is instead a single concave U-shaped STL (palm and
/// fingers in one mesh, fingers along tool z, mounted beyond tool0's 6 cm tool volume, the gap
/// centred 11 cm out), as many vendors ship it. With `min_triangles`, every mesh file is
/// subdivided to at least that many triangles (same shapes, the size of vendors' meshes). With
/// `seven_dof`, a roll joint about the upper arm's own axis is added after the shoulder lift
/// (a redundant 7-DOF arm of the same geometry, named ur5e_mesh_gripper_7dof).
inline std::string writeUr5eMeshGripper(const std::filesystem::path& dir, int self_samples = 4000,
                                        bool one_piece_gripper = false, int min_triangles = 0,
                                        bool seven_dof = false) {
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
    saveMesh(withAtLeast(noisyMesh(Cylinder{std::stod(m[1].str()), std::stod(m[2].str())},
                                   static_cast<uint64_t>(k)),
                         min_triangles),
             (dir / file).string(), "stlb");
    out += urdf.substr(last, static_cast<size_t>(m.position(0)) - last) + "<mesh filename=\"" +
           file + "\"/>";
    last = static_cast<size_t>(m.position(0) + m.length(0));
  }
  out += urdf.substr(last);
  saveMesh(withAtLeast(noisyMesh(Box{Eigen::Vector3d(0.09, 0.04, 0.05)}, 101), min_triangles),
           (dir / "palm.stl").string(), "stlb");
  saveMesh(
      withAtLeast(noisyMesh(Box{Eigen::Vector3d(0.014, 0.02, 0.055)}, 102, 0.001), min_triangles),
      (dir / "finger.stl").string(), "stlb");
  saveMesh(withAtLeast(uShapeMesh(), min_triangles), (dir / "u_gripper.stl").string(), "stlb");
  const std::string gripper = one_piece_gripper ? std::string(R"(
  <link name="gripper_palm"><collision><geometry><mesh filename="u_gripper.stl"/></geometry></collision></link>
  <joint name="tool0_palm" type="fixed"><parent link="tool0"/><child link="gripper_palm"/><origin xyz="0 0 0.06"/></joint>
</robot>)")
                                                : std::string(R"(
  <link name="gripper_palm"><collision><origin xyz="0 0 0.025"/><geometry><mesh filename="palm.stl"/></geometry></collision></link>
  <link name="finger_left"><collision><origin xyz="0 0 0.0275"/><geometry><mesh filename="finger.stl"/></geometry></collision></link>
  <link name="finger_right"><collision><origin xyz="0 0 0.0275"/><geometry><mesh filename="finger.stl"/></geometry></collision></link>
  <joint name="tool0_palm" type="fixed"><parent link="tool0"/><child link="gripper_palm"/></joint>
  <joint name="palm_left" type="fixed"><parent link="gripper_palm"/><child link="finger_left"/><origin xyz="0.03 0 0.05"/></joint>
  <joint name="palm_right" type="fixed"><parent link="gripper_palm"/><child link="finger_right"/><origin xyz="-0.03 0 0.05"/></joint>
</robot>)");
  out = std::regex_replace(out, std::regex(R"(</robot>\s*$)"), gripper);
  const std::string name = seven_dof ? "ur5e_mesh_gripper_7dof" : "ur5e_mesh_gripper";
  out = std::regex_replace(out, std::regex(R"re(<robot name="[^"]*")re"),
                           "<robot name=\"" + name + "\"");
  if (seven_dof) {
    const std::string lift = R"(<child link="upper_arm_link"/>)";
    const size_t at = out.find(lift);
    if (at == std::string::npos) throw Error("writeUr5eMeshGripper: no shoulder lift joint");
    out.replace(at, lift.size(), R"(<child link="upper_arm_roll_link"/>)");
    out = std::regex_replace(out, std::regex(R"(</robot>\s*$)"), R"(
  <link name="upper_arm_roll_link"/>
  <joint name="upper_arm_roll_joint" type="revolute">
    <parent link="upper_arm_roll_link"/>
    <child link="upper_arm_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
</robot>)");
  }
  const std::string path = (dir / (name + ".urdf")).string();
  std::ofstream(path) << out;
  RobotModel robot = RobotModel::fromUrdfFile(path);
  SelfCollisionSettings settings;
  settings.samples = self_samples;
  robot.setDisabledPairs(computeDisabledPairs(robot, settings).disabled);
  robot.saveConfig((dir / (name + ".fmp.json")).string());
  return path;
}

}  // namespace fmp::test
