// Shared fixtures of the evaluator tests: the UR5e, a wall scene, a small synthetic suite file.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "common/fixtures.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/path_metrics.h"
#include "fmp/db/database.h"
#include "fmp/db/provenance.h"
#include "fmp/evaluator/suite.h"
#include "fmp/generator/scene_store.h"

namespace fmp::evaluator::test {

using fmp::test::TempDir;
using fmp::test::ur5e;

inline Eigen::VectorXd q6(double a, double b, double c, double d, double e, double f) {
  Eigen::VectorXd q(6);
  q << a, b, c, d, e, f;
  return q;
}

/// A wall between two arm poses: the straight joint-space line from start() to goal() hits it.
inline std::vector<Obstacle> wallScene() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(-0.6, 0.0, 0.35);
  return {{"wall", Box{Eigen::Vector3d(0.05, 0.4, 0.5)}, pose}};
}
inline Eigen::VectorXd start() { return q6(-1.2, -1.2, 1.6, -1.9, -1.57, 0); }
inline Eigen::VectorXd goal() { return q6(1.2, -1.2, 1.6, -1.9, -1.57, 0); }

inline Eigen::Isometry3d tipPose(const Eigen::VectorXd& q) {
  KinematicsData kin(ur5e());
  forwardKinematics(ur5e(), kin, q);
  return endEffectorPose(ur5e(), kin);
}

/// Straight joint-space line a -> b in `steps` equal steps (steps + 1 waypoints).
inline JointPath line(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int steps) {
  JointPath p;
  for (int i = 0; i <= steps; ++i) p.push_back(a + (b - a) * (static_cast<double>(i) / steps));
  return p;
}

/// A file with two scenes (`tabletop`: empty, `box`: the wall), `per_family` start/goal problems
/// each (the wall fixture's, the goal's pan varied a little per problem), and a suite of them.
inline SuiteInfo makeSyntheticSuite(const std::string& path, int per_family = 2,
                                    const std::string& name = "tiny") {
  {
    db::Database db = db::Database::open(path);
    const int64_t run = db::beginRun(db, {"import", std::nullopt, "{}", "test fixture"});
    const int64_t robot = generator::ensureRobot(db, ur5e(), run);
    for (const std::string family : {"tabletop", "box"}) {
      generator::Scene scene;
      scene.family = family;
      if (family == "box") scene.obstacles = wallScene();
      for (int i = 0; i < 32; ++i)
        scene.points.emplace_back(0.01f * static_cast<float>(i), 0.5f, 0.2f);
      const int64_t scene_id =
          generator::insertScene(db, run, std::nullopt, 7, std::nullopt, scene);
      for (int k = 0; k < per_family; ++k) {
        generator::Problem p;
        p.scene_id = scene_id;
        p.robot_id = robot;
        p.family = family;
        p.split = "heldout";
        p.seed = k;
        p.start = start();
        p.goal = goal();
        p.goal[0] -= 0.05 * k;
        p.goal_pose = tipPose(p.goal);
        p.problem_index = k;
        p.start_kind = "imported";
        generator::insertProblem(db, run, p);
      }
    }
    db::endRun(db, run, "done");
  }
  SuiteSettings s;
  s.name = name;
  s.out = path;
  s.from_existing = true;
  s.per_family = 0;
  s.families.clear();
  return makeSuite(s, ur5e());
}

}  // namespace fmp::evaluator::test
