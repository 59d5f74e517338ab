// Writes a MoveIt-format problem set for a mesh robot with a gripper, in MotionBenchMaker's
// layout: OUT_DIR/<family>/sceneNNNN.yaml (moveit_msgs/PlanningScene) and requestNNNN.yaml
// (MotionPlanRequest with joint goals), numbered from 0001.
//
// Usage: moveit_set OUT_DIR [PROBLEMS_PER_FAMILY] [SEED] [fingers|u|vendor|vendor7]
// OUT_DIR gets robot/ (fmp's UR5e with STL links and a mesh gripper, its self-collision config)
// and the families cage, shelf and table. With `u`, the gripper is one concave U-shaped mesh and
// a fourth family, grasp, puts a small can between its fingers at the goal (free for the true
// mesh, in collision for its convex hull). `vendor` is `u` with every mesh file subdivided to at
// least 40,000 triangles (the same shapes at the size of vendors' meshes); `vendor7` adds a roll
// joint about the upper arm (a redundant 7-DOF arm of the same geometry). Goals put the gripper
// inside the cage, between shelf boards or just above the table; starts are free configurations
// whose straight joint-space segment to the goal collides (no trivial problems). Everything is
// checked with Bullet, the gripper as convex pieces. The files are then read with `fmp import
// moveit --dir`.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "fmp/core/collision_world.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "mesh_robot.h"

namespace {

using fmp::Obstacle;

Eigen::Isometry3d at(double x, double y, double z, double yaw = 0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

struct Family {
  std::string name;
  std::vector<Obstacle> obstacles;
  Eigen::AlignedBox3d
      goal_region;  ///< where the gripper's tool point must be at the goal (base frame)
};

/// A cage: floor and roof plates and six bars around an opening that faces the robot.
Family cage(fmp::Rng& rng) {
  const double x = 0.5 + 0.15 * fmp::uniform01(rng), y = (fmp::uniform01(rng) - 0.5) * 0.5,
               z = 0.25 + 0.15 * fmp::uniform01(rng);
  const double half = 0.16, height = 0.34;
  Family f{"cage", {}, {}};
  f.obstacles.push_back({"floor", fmp::Box{Eigen::Vector3d(2 * half + 0.04, 2 * half + 0.04, 0.02)},
                         at(x, y, z - 0.01)});
  f.obstacles.push_back({"roof", fmp::Box{Eigen::Vector3d(2 * half + 0.04, 2 * half + 0.04, 0.02)},
                         at(x, y, z + height + 0.01)});
  const double bars[6][2] = {{half, half},  {half, -half},  {half, 0},
                             {-half, half}, {-half, -half}, {0, half + 0.0}};
  for (int i = 0; i < 6; ++i) {
    f.obstacles.push_back({"bar" + std::to_string(i), fmp::Cylinder{0.012, height},
                           at(x + bars[i][0], y + bars[i][1], z + height / 2)});
  }
  f.obstacles.push_back({"bar6", fmp::Cylinder{0.012, height}, at(x, y - half, z + height / 2)});
  f.goal_region = Eigen::AlignedBox3d(Eigen::Vector3d(x - 0.08, y - 0.08, z + 0.08),
                                      Eigen::Vector3d(x + 0.08, y + 0.08, z + height - 0.08));
  return f;
}

/// A bookshelf facing the robot: sides, back and three boards.
Family shelf(fmp::Rng& rng) {
  const double yaw = (fmp::uniform01(rng) - 0.5) * 1.2;
  const double r = 0.6 + 0.1 * fmp::uniform01(rng);
  const Eigen::Vector3d c(r * std::cos(yaw), r * std::sin(yaw), 0.0);
  Family f{"shelf", {}, {}};
  const double w = 0.7, d = 0.3, top = 1.1;
  auto place = [&](const std::string& name, const Eigen::Vector3d& size, double u, double v,
                   double z) {
    // (u, v): depth and width offsets in the shelf frame, whose depth axis points away from the
    // robot.
    const Eigen::Vector3d p = c + Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0) * u +
                              Eigen::Vector3d(-std::sin(yaw), std::cos(yaw), 0) * v;
    f.obstacles.push_back({name, fmp::Box{size}, at(p.x(), p.y(), z, yaw)});
  };
  place("back", Eigen::Vector3d(0.02, w, top), d / 2, 0, top / 2);
  place("left", Eigen::Vector3d(d, 0.02, top), 0, w / 2, top / 2);
  place("right", Eigen::Vector3d(d, 0.02, top), 0, -w / 2, top / 2);
  for (int k = 0; k < 3; ++k)
    place("board" + std::to_string(k), Eigen::Vector3d(d, w, 0.02), 0, 0, 0.2 + 0.3 * k);
  // Tool between boards 0 and 1 or 1 and 2, inside the shelf's depth.
  const double z0 = fmp::uniform01(rng) < 0.5 ? 0.3 : 0.6;
  f.goal_region = Eigen::AlignedBox3d(Eigen::Vector3d(c.x() - 0.1, c.y() - 0.15, z0 - 0.02),
                                      Eigen::Vector3d(c.x() + 0.1, c.y() + 0.15, z0 + 0.08));
  return f;
}

/// A table with cans and boxes on it.
Family table(fmp::Rng& rng) {
  Family f{"table", {}, {}};
  const double x = 0.55 + 0.1 * fmp::uniform01(rng), top = 0.05 + 0.1 * fmp::uniform01(rng);
  f.obstacles.push_back({"table", fmp::Box{Eigen::Vector3d(0.6, 1.2, 0.04)}, at(x, 0, top - 0.02)});
  for (int i = 0; i < 6; ++i) {
    const double ox = x + (fmp::uniform01(rng) - 0.5) * 0.5, oy = (fmp::uniform01(rng) - 0.5) * 1.0;
    const double h = 0.08 + 0.15 * fmp::uniform01(rng);
    if (i % 2) {
      f.obstacles.push_back({"can" + std::to_string(i),
                             fmp::Cylinder{0.03 + 0.02 * fmp::uniform01(rng), h},
                             at(ox, oy, top + h / 2)});
    } else {
      f.obstacles.push_back({"box" + std::to_string(i),
                             fmp::Box{Eigen::Vector3d(0.06 + 0.06 * fmp::uniform01(rng), 0.06, h)},
                             at(ox, oy, top + h / 2, fmp::uniform01(rng) * 3)});
    }
  }
  f.goal_region = Eigen::AlignedBox3d(Eigen::Vector3d(x - 0.25, -0.5, top + 0.06),
                                      Eigen::Vector3d(x + 0.25, 0.5, top + 0.2));
  return f;
}

/// A table, and a can held between the gripper's fingers at the goal (placed once the goal is
/// drawn).
Family grasp(fmp::Rng& rng) {
  Family f = table(rng);
  f.name = "grasp";
  f.obstacles.resize(1);  // the table only; the held can comes with the goal
  return f;
}

std::string pose(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  std::ostringstream s;
  s.precision(17);
  s << "position: {x: " << t.translation().x() << ", y: " << t.translation().y()
    << ", z: " << t.translation().z() << "}\n          orientation: {x: " << q.x()
    << ", y: " << q.y() << ", z: " << q.z() << ", w: " << q.w() << "}";
  return s.str();
}

/// The allowed collision matrix as MotionBenchMaker's scene files carry it: every robot link,
/// each row a plain list of booleans (`- [false, true, ...]`), true for the pairs the robot's
/// config disables; the objects are not in it, so they collide with everything.
void writeAllowedCollisionMatrix(std::ofstream& out, const fmp::RobotModel& robot) {
  std::vector<std::string> names;
  for (const fmp::Link& l : robot.links()) names.push_back(l.name);
  auto disabled = [&](const std::string& a, const std::string& b) {
    for (const fmp::DisabledPair& p : robot.disabledPairs()) {
      if ((p.link_a == a && p.link_b == b) || (p.link_a == b && p.link_b == a)) return true;
    }
    return a == b;
  };
  out << "allowed_collision_matrix:\n  entry_names:\n";
  for (const std::string& n : names) out << "    - " << n << "\n";
  out << "  entry_values:\n";
  for (const std::string& a : names) {
    out << "    - [";
    for (size_t k = 0; k < names.size(); ++k)
      out << (k ? ", " : "") << (disabled(a, names[k]) ? "true" : "false");
    out << "]\n";
  }
}

void writeScene(const std::string& path, const std::string& name,
                const std::vector<Obstacle>& obstacles, const fmp::RobotModel& robot) {
  std::ofstream out(path);
  out.precision(17);
  out << "# moveit_msgs/PlanningScene written by fmp's bench/moveit_set\nname: " << name
      << "\nrobot_model_name: " << robot.name()
      << "\nis_diff: true\nworld:\n  collision_objects:\n";
  for (const Obstacle& o : obstacles) {
    out << "    - id: " << o.name
        << "\n      header:\n        frame_id: base_link\n      primitives:\n";
    if (const auto* b = std::get_if<fmp::Box>(&o.shape)) {
      out << "        - type: box\n          dimensions: [" << b->size_m.x() << ", "
          << b->size_m.y() << ", " << b->size_m.z() << "]\n";
    } else if (const auto* c = std::get_if<fmp::Cylinder>(&o.shape)) {
      out << "        - type: cylinder\n          dimensions: [" << c->length_m << ", "
          << c->radius_m << "]\n";
    }
    out << "      primitive_poses:\n        - " << pose(o.base_T_shape)
        << "\n      operation: add\n";
  }
  writeAllowedCollisionMatrix(out, robot);
}

void writeRequest(const std::string& path, const fmp::RobotModel& robot,
                  const Eigen::VectorXd& start, const Eigen::VectorXd& goal) {
  std::ofstream out(path);
  out.precision(17);
  const std::vector<std::string> names = robot.chainJointNames();
  out << "# moveit_msgs/MotionPlanRequest written by fmp's bench/moveit_set\ngroup_name: "
         "manipulator\nplanner_id: RRTConnect\n"
      << "num_planning_attempts: 1\nallowed_planning_time: 5.0\nstart_state:\n  joint_state:\n    "
         "header:\n      frame_id: base_link\n"
      << "    name: [";
  for (size_t j = 0; j < names.size(); ++j) out << (j ? ", " : "") << names[j];
  out << "]\n    position: [";
  for (int j = 0; j < start.size(); ++j) out << (j ? ", " : "") << start[j];
  out << "]\ngoal_constraints:\n  - name: goal\n    joint_constraints:\n";
  for (int j = 0; j < goal.size(); ++j) {
    out << "      - {joint_name: " << names[static_cast<size_t>(j)] << ", position: " << goal[j]
        << ", tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::cout << "usage: moveit_set OUT_DIR [PROBLEMS_PER_FAMILY=10] [SEED=1] "
                 "[fingers|u|vendor|vendor7]\n";
    return argc < 2 ? 2 : 0;
  }
  const std::filesystem::path out(argv[1]);
  const int per_family = argc > 2 ? std::atoi(argv[2]) : 10;
  const uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
  const std::string gripper = argc > 4 ? argv[4] : "fingers";
  const bool seven_dof = gripper == "vendor7";
  const bool vendor = gripper == "vendor" || seven_dof;
  const bool u_gripper = gripper == "u" || vendor;
  if (!u_gripper && gripper != "fingers") {
    std::cerr << "moveit_set: gripper: expected fingers, u, vendor or vendor7, got '" << gripper
              << "'\n";
    return 2;
  }
  std::filesystem::create_directories(out);
  const fmp::RobotModel robot = fmp::RobotModel::fromUrdfFile(fmp::test::writeUr5eMeshGripper(
      out / "robot", 4000, u_gripper, vendor ? 40000 : 0, seven_dof));
  fmp::CollisionWorld world(robot);
  fmp::KinematicsData kin(robot);
  // The gripper's tool point: between the fingertips (the U gripper's gap centre).
  const int palm = robot.linkIndex("gripper_palm");
  const Eigen::Vector3d tool_palm(0, 0, u_gripper ? 0.05 : 0.09);
  std::vector<std::string> families = {"cage", "shelf", "table"};
  if (u_gripper) families.push_back("grasp");
  for (size_t family = 0; family < families.size(); ++family) {
    const std::string& name = families[family];
    fmp::Rng rng(fmp::deriveSeed(seed, {family}));
    int written = 0;
    for (int attempt = 0; written < per_family && attempt < per_family * 50; ++attempt) {
      Family f = name == "cage"    ? cage(rng)
                 : name == "shelf" ? shelf(rng)
                 : name == "table" ? table(rng)
                                   : grasp(rng);
      world.setObstacles(f.obstacles);
      Eigen::VectorXd goal, start;
      for (int k = 0; k < 200000 && goal.size() == 0; ++k) {
        const Eigen::VectorXd q = robot.randomConfiguration(rng);
        fmp::forwardKinematics(robot, kin, q);
        if (f.goal_region.contains(kin.base_T_link[static_cast<size_t>(palm)] * tool_palm) &&
            !world.inCollision(q))
          goal = q;
      }
      if (goal.size() == 0) continue;
      if (name == "grasp") {
        // A can across the gap, its axis along the gripper's depth (y): 3 cm long, 1.5 cm radius.
        fmp::forwardKinematics(robot, kin, goal);
        const Eigen::Isometry3d gripper = kin.base_T_link[static_cast<size_t>(palm)];
        Eigen::Isometry3d can = gripper * Eigen::Translation3d(tool_palm);
        can.linear() = gripper.linear() *
                       Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
        f.obstacles.push_back({"held_can", fmp::Cylinder{0.015, 0.03}, can});
        world.setObstacles(f.obstacles);
        if (world.inCollision(goal)) continue;
      }
      for (int k = 0; k < 2000 && start.size() == 0; ++k) {
        const Eigen::VectorXd q = robot.randomConfiguration(rng);
        if (!world.inCollision(q) && !world.segmentFree(q, goal, 0.01)) start = q;
      }
      if (start.size() == 0) continue;
      ++written;
      char number[16];
      std::snprintf(number, sizeof number, "%04d", written);
      std::filesystem::create_directories(out / name);
      writeScene((out / name / ("scene" + std::string(number) + ".yaml")).string(),
                 name + "_" + number, f.obstacles, robot);
      writeRequest((out / name / ("request" + std::string(number) + ".yaml")).string(), robot,
                   start, goal);
    }
    std::cout << name << ": " << written << " problems\n";
  }
  std::cout << "robot: " << robot.source() << "\n";
  return 0;
}
