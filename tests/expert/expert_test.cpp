// The expert: OMPL seeds, Ipopt optimisation, independent verification, and resumable batches.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <thread>

#include "common/fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/db/database.h"
#include "fmp/expert/batch.h"
#include "fmp/generator/generate.h"

namespace fmp::expert {
namespace {

using fmp::test::ur5e;

Eigen::VectorXd q6(double a, double b, double c, double d, double e, double f) {
  Eigen::VectorXd q(6);
  q << a, b, c, d, e, f;
  return q;
}

/// A wall between two arm poses: the straight joint-space line hits it.
std::vector<Obstacle> wallScene() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  // At shoulder pan 0 this arm pose puts the wrist at x = -0.5 .. -0.6 m, 0.3 - 0.4 m high.
  pose.translation() = Eigen::Vector3d(-0.6, 0.0, 0.35);
  return {{"wall", Box{Eigen::Vector3d(0.05, 0.4, 0.5)}, pose}};
}

class ExpertFixture : public ::testing::Test {
 protected:
  void SetUp() override { world_.setObstacles(wallScene()); }
  CollisionWorld world_{ur5e()};
  Eigen::VectorXd start_ = q6(-1.2, -1.2, 1.6, -1.9, -1.57, 0);
  Eigen::VectorXd goal_ = q6(1.2, -1.2, 1.6, -1.9, -1.57, 0);
};

TEST_F(ExpertFixture, TheProblemIsNotTrivial) {
  EXPECT_FALSE(world_.inCollision(start_));
  EXPECT_FALSE(world_.inCollision(goal_));
  EXPECT_FALSE(world_.segmentFree(start_, goal_, 0.01));
}

TEST_F(ExpertFixture, RrtConnectFindsAValidPathAndShortcuttingShortensIt) {
  seedOmpl(1);
  PlannerSettings s;
  s.seed = 3;
  const PlanResult r = planPath(world_, start_, goal_, s);
  ASSERT_EQ(r.status, PlanStatus::Solved);
  EXPECT_LE(pathLength(r.simplified), pathLength(r.raw) + 1e-9);
  for (size_t t = 1; t < r.simplified.size(); ++t)
    EXPECT_TRUE(world_.segmentFree(r.simplified[t - 1], r.simplified[t], 0.01));
  // Same seed, same path.
  const PlanResult again = planPath(world_, start_, goal_, s);
  ASSERT_EQ(again.raw.size(), r.raw.size());
  for (size_t t = 0; t < r.raw.size(); ++t) EXPECT_EQ(again.raw[t], r.raw[t]);
  // Start in collision is reported, not planned.
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = Eigen::Vector3d(0, 0, 0.4);
  world_.addObstacle({"pillar", Box{Eigen::Vector3d(0.3, 0.3, 0.3)}, inside});
  EXPECT_EQ(planPath(world_, q6(0, -1.57, 0, -1.57, 0, 0), goal_, s).status,
            PlanStatus::InvalidStart);
}

TEST_F(ExpertFixture, AStepRangeIsTakenByPlannersThatHaveOneAndRefusedByTheOthers) {
  seedOmpl(1);
  PlannerSettings s;
  s.seed = 3;
  s.time_limit_s = 2.0;
  s.range_rad = 0.5;
  for (const std::string planner : {"rrtc", "est"}) {
    s.planner = planner;
    EXPECT_EQ(planPath(world_, start_, goal_, s).status, PlanStatus::Solved) << planner;
  }
  // A range changes RRT-Connect's tree: another raw path than its default range.
  s.planner = "rrtc";
  const PlanResult short_steps = planPath(world_, start_, goal_, s);
  s.range_rad = 0.0;
  const PlanResult default_steps = planPath(world_, start_, goal_, s);
  EXPECT_NE(short_steps.raw.size(), default_steps.raw.size());
  // No range given: RRT-Connect takes fmp's default step, the others OMPL's; bitstar and prm,
  // which have no range, are not handed one.
  for (const std::string planner : {"rrtc", "rrt", "est", "bitstar", "prm"}) {
    s.planner = planner;
    EXPECT_EQ(effectiveRangeRad(s), planner == "rrtc" ? kRrtcRangeRad : 0.0) << planner;
  }
  s.planner = "bitstar";
  EXPECT_EQ(planPath(world_, start_, goal_, s).status, PlanStatus::Solved);
  s.range_rad = 0.5;
  s.planner = "est";
  EXPECT_EQ(effectiveRangeRad(s), 0.5);
  for (const std::string planner : {"bitstar", "prm"}) {
    s.planner = planner;
    EXPECT_TRUE(
        fmp::test::hasSubstr(fmp::test::errorMessage([&] { planPath(world_, start_, goal_, s); }),
                             "planner '" + planner + "' has no step range"))
        << planner;
  }
}

TEST_F(ExpertFixture, ExpertTrajectoryIsVerifiedSmoothAndClear) {
  seedOmpl(1);
  ExpertSettings s;
  // Generous budgets: the outcome must not depend on the build's speed (sanitizers are ~8x slower).
  s.optimizer.max_cpu_s = 60;
  s.problem_timeout_s = 120;
  const ExpertResult r = solveExpert(world_, start_, goal_, s, 7);
  ASSERT_EQ(r.status, ExpertStatus::Success) << r.detail;
  // K from the seed's largest joint travel at the waypoint spacing.
  ASSERT_EQ(static_cast<int>(r.path.size()), waypointCount(r.seed_simplified, s.optimizer));
  EXPECT_GT(r.path.size(), 20u);  // 2.4 rad of shoulder pan at 0.08 rad
  EXPECT_LE(static_cast<int>(r.path.size()), s.optimizer.waypoints);
  EXPECT_EQ(r.path.front(), start_);
  EXPECT_EQ(r.path.back(), goal_);
  EXPECT_LE(maxStep(r.path), s.optimizer.max_step_rad + 1e-6);
  // Converged solves keep d_safe at the constrained samples; an iterate cut short by Ipopt's
  // iteration limit is accepted only when collision-free, so it keeps some clearance.
  if (r.detail.find("Solve") != std::string::npos) {
    EXPECT_GE(r.min_clearance_m, s.optimizer.safety_distance_m - 3e-3) << r.detail;
  }
  EXPECT_GT(r.min_clearance_m, 0.0) << r.detail;
  EXPECT_TRUE(verifyTrajectory(world_, r.path, start_, goal_, s.optimizer.max_step_rad, 0.01).ok);
  // Smoother than the shortcut seed resampled to the same number of waypoints.
  const JointPath seed = resampleUniform(r.seed_simplified, static_cast<int>(r.path.size()));
  EXPECT_LT(pathSmoothness(r.path), pathSmoothness(seed));
  EXPECT_LT(pathLength(r.path), pathLength(r.seed_raw) + 1e-9);
}

/// Least Bullet and sphere-model scene distance over every point the verifier visits (0.01 rad).
std::pair<double, double> leastAlongPath(CollisionWorld& bullet, SphereChecker& spheres,
                                         const JointPath& path) {
  double b = 1.0, s = 1.0;
  for (size_t t = 1; t < path.size(); ++t) {
    const int n = segmentSteps(path[t - 1], path[t], 0.01);
    for (int i = 0; i <= n; ++i) {
      const Eigen::VectorXd q = segmentPoint(path[t - 1], path[t], i, n);
      b = std::min(b, bullet.sceneDistance(q, 0.1).distance_m);
      s = std::min(s, spheres.sceneDistance(q, 0.1).distance_m);
    }
  }
  return {b, s};
}

TEST_F(ExpertFixture, ConvergedClearanceRowsHoldAlongEverySegmentAtTheVerifierResolution) {
  seedOmpl(1);
  ScreenedChecker screen(ur5e());
  screen.setObstacles(wallScene());
  int moving = 0;
  for (int body : ur5e().bodies()) moving += ur5e().ancestorJoints(body).empty() ? 0 : 1;
  EXPECT_EQ(moving, 6);  // shoulder .. wrist 3; the base has no row
  OptimizerSettings os;
  os.max_cpu_s = 60;
  // Run to Ipopt's usual convergence (the default stops at the first acceptable iterate, which
  // may leave the path short of touching the wall's d_safe).
  os.acceptable_iterations = 5;
  os.stall_window = 0;
  // A seed with 8 cm of Bullet clearance is clear of d_safe on the sphere model too (its end
  // caps bulge up to ~4 cm), so every row starts feasible and is held at d_safe.
  for (double margin : {0.08, 0.015}) {
    SCOPED_TRACE(margin);
    PlannerSettings ps;
    ps.seed = 3;
    ps.shortcut_clearance_m = margin;
    const PlanResult plan = planPath(screen, start_, goal_, ps);
    ASSERT_EQ(plan.status, PlanStatus::Solved);
    const OptimizeResult r = optimizeTrajectory(screen, plan.simplified, os);
    ASSERT_TRUE(r.status == OptimizeStatus::Converged || r.status == OptimizeStatus::Acceptable)
        << r.ipopt_status;
    EXPECT_LT(r.iterations, 60);
    EXPECT_EQ(r.clearance_rows, (r.waypoints - 1) * moving);
    const auto [bullet, spheres] = leastAlongPath(world_, screen.spheres(), r.path);
    EXPECT_LE(spheres, bullet + 1e-9);  // the sphere model is conservative
    if (margin > 0.05) {
      EXPECT_EQ(r.initial_violations, 0);
      EXPECT_GE(r.initial_min_clearance_m, os.safety_distance_m);
      // The swept rows held every verifier point at d_safe (2 mm for the sampling offset and
      // Ipopt's tolerance), and the wall made them bind somewhere (the soft minimum keeps up to
      // τ·ln(terms) more).
      EXPECT_GE(spheres, os.safety_distance_m - 2e-3);
      EXPECT_LT(spheres, 0.025);
    } else {
      // 1.5 cm of Bullet clearance is below d_safe for the spheres in places: those rows may not
      // get worse than the seed's, and the path stays free for Bullet.
      EXPECT_GT(r.initial_violations, 0);
      EXPECT_GE(spheres, r.initial_min_clearance_m - 1e-3);
      EXPECT_GT(bullet, 0.0);
    }
  }
}

TEST_F(ExpertFixture, TheStallRuleStopsIpoptAtItsBestFeasiblePoint) {
  seedOmpl(1);
  ScreenedChecker screen(ur5e());
  screen.setObstacles(wallScene());
  PlannerSettings ps;
  ps.seed = 3;
  ps.shortcut_clearance_m = 0.08;
  const PlanResult plan = planPath(screen, start_, goal_, ps);
  ASSERT_EQ(plan.status, PlanStatus::Solved);
  OptimizerSettings os;
  os.max_cpu_s = 60;
  os.acceptable_iterations = 5;
  os.stall_window = 0;
  const OptimizeResult full = optimizeTrajectory(screen, plan.simplified, os);
  ASSERT_TRUE(full.status == OptimizeStatus::Converged || full.status == OptimizeStatus::Acceptable)
      << full.ipopt_status;
  ASSERT_GT(full.iterations, 4);
  // Any gap: the rule fires at the first iterate past the window once a feasible point better
  // than the initial guess is held, and that point is the result.
  os.stall_window = 3;
  os.stall_gap = 1e6;
  const OptimizeResult cut = optimizeTrajectory(screen, plan.simplified, os);
  EXPECT_EQ(cut.status, OptimizeStatus::Stalled) << cut.ipopt_status;
  EXPECT_STREQ(optimizeStatusName(cut.status), "stalled");
  EXPECT_EQ(cut.ipopt_status, "Stalled_At_Best_Feasible");
  EXPECT_TRUE(cut.best_feasible);
  EXPECT_LT(cut.iterations, full.iterations);
  EXPECT_GE(cut.iterations, os.stall_window - 1);  // Ipopt counts from iterate 0
  EXPECT_GE(cut.objective, full.objective - 1e-9);
  EXPECT_TRUE(verifyTrajectory(world_, cut.path, start_, goal_, os.max_step_rad, 0.01).ok);
  // No gap at all: a stall needs the held point to be no worse than every recent iterate.
  os.stall_gap = 0;
  const OptimizeResult strict = optimizeTrajectory(screen, plan.simplified, os);
  EXPECT_GE(strict.iterations, cut.iterations);
  os.stall_window = -1;
  try {
    optimizeTrajectory(screen, plan.simplified, os);
    FAIL() << "a negative stall_window was taken";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "optimizer: stall_window must be >= 0, got -1");
  }
}

TEST(ExpertSettingsJson, EveryFieldRoundTripsAndAMissingOneKeepsItsDefault) {
  ExpertSettings dut;
  dut.planner.planner = "bitstar";
  dut.planner.shortcut_clearance_m = 0.02;
  dut.optimizer.waypoints = 96;
  dut.optimizer.softmin_m = 0.004;
  dut.optimizer.keep_initial_clearance = false;
  dut.optimizer.corridor_rad = 0.25;
  dut.seed_attempts = 5;
  dut.run_seed = 12345678901ULL;
  dut.checker = CheckerKind::Bullet;
  dut.fallback_max_jerk = 0.02;
  const nlohmann::json j = dut.toJson();
  EXPECT_EQ(ExpertSettings::fromJson(j).toJson(), j);
  EXPECT_EQ(ExpertSettings::fromJson(j).configHash(), dut.configHash());
  EXPECT_EQ(j.at("/optimizer/waypoints"_json_pointer), 96);
  EXPECT_EQ(j.at("checker"), "bullet");
  // Every field changes the hash (one changed here), and a file without a field loads its default.
  ExpertSettings other = dut;
  other.optimizer.check_resolution_rad = 0.02;
  EXPECT_NE(other.configHash(), dut.configHash());
  nlohmann::json old = j;
  old["optimizer"].erase("softmin_m");
  EXPECT_EQ(ExpertSettings::fromJson(old).optimizer.softmin_m,
            ExpertSettings().optimizer.softmin_m);
  EXPECT_EQ(ExpertSettings::fromJson(old).optimizer.waypoints, 96);
  // A value of the wrong type is refused with its path.
  nlohmann::json bad = j;
  bad["optimizer"]["waypoints"] = "many";
  try {
    ExpertSettings::fromJson(bad);
    FAIL() << "a string was taken for /optimizer/waypoints";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "expert settings JSON: /optimizer/waypoints: expected number, got \"many\"");
  }
  EXPECT_THROW(ExpertSettings::fromJson(nlohmann::json::array()), Error);
}

TEST(WaypointCount, FollowsTheLargestJointTravelWithinItsBounds) {
  OptimizerSettings s;  // 0.08 rad spacing, K in [8, 128]
  const JointPath pan = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1.2, 0.1),
                         Eigen::Vector2d(2.4, 0.1)};
  EXPECT_EQ(waypointCount(pan, s), 31);  // 2.4 rad / 0.08 + 1
  EXPECT_EQ(waypointCount({Eigen::Vector2d(0, 0), Eigen::Vector2d(0.1, 0)}, s), 8);
  EXPECT_EQ(waypointCount({Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 9.0)}, s),
            114);  // 112.5 -> 113 steps
  EXPECT_EQ(waypointCount({Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 12.0)}, s), 128);
  s.waypoint_spacing_rad = 0;
  EXPECT_EQ(waypointCount(pan, s), 128);
}

TEST(StepBoundCount, IsTheLeastKWhoseStepsMeetTheBound) {
  OptimizerSettings s;  // 0.12 rad step bound, K at most 128
  // 20 rad needs 167 steps of at most 0.12 rad: 127 would make 0.157 rad steps.
  const JointPath shoulder = {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 20.0)};
  EXPECT_EQ(stepBoundCount(shoulder, s.max_step_rad, s.waypoints), 168);
  EXPECT_EQ(waypointCount(shoulder, s), 128);  // the cap; the expert raises it (see below)
  // Whole steps per segment: 2 x 0.13 rad is 3 steps by travel, but each segment needs 2.
  const JointPath bent = {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.13, 0),
                          Eigen::Vector2d(0.13, 0.13)};
  EXPECT_EQ(stepBoundCount(bent, s.max_step_rad, s.waypoints), 5);
  EXPECT_GT(maxStep(resampleKeepingVertices(bent, 4)), s.max_step_rad);
  // A path without travel needs its two ends.
  EXPECT_EQ(stepBoundCount({Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)}, 0.12, 128), 2);
  // Untrusted input cannot make it unbounded.
  EXPECT_EQ(stepBoundCount({Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 1e9)}, 0.12, 128), 2048);
}

TEST_F(ExpertFixture, ASeedLongerThanTheWaypointCapStillMeetsTheStepBound) {
  // 2.4 rad of shoulder pan needs at least 21 waypoints at 0.12 rad: with K capped at 12 the
  // initial guess breaks the step bound, Ipopt reports the NLP infeasible and the seed fallback
  // is refused for the same step (the 7-DOF mesh arm's long seeds against K = 128); the expert
  // then optimises the seed again at the K the bound needs.
  seedOmpl(1);
  ExpertSettings s;
  s.optimizer.waypoints = 12;
  s.seed_attempts = 1;
  s.optimizer.max_cpu_s = 60;
  s.problem_timeout_s = 120;
  ScreenedChecker screen(ur5e());
  screen.setObstacles(wallScene());
  const ExpertResult r = solveExpert(world_, screen, start_, goal_, s, 7);
  ASSERT_EQ(r.status, ExpertStatus::Success) << r.detail;
  EXPECT_GE(static_cast<int>(r.path.size()),
            stepBoundCount(r.seed_simplified, s.optimizer.max_step_rad, s.optimizer.waypoints));
  EXPECT_GT(static_cast<int>(r.path.size()), s.optimizer.waypoints);
  EXPECT_NE(r.detail.find("the shortest long seed at K = "), std::string::npos) << r.detail;
  EXPECT_LE(maxStep(r.path), s.optimizer.max_step_rad + 1e-6);
  EXPECT_TRUE(verifyTrajectory(world_, r.path, start_, goal_, s.optimizer.max_step_rad, 0.01).ok);
}

TEST_F(ExpertFixture, SeedFallbackStoresTheSeedWhenTheOptimiserCannotMeetItsConstraints) {
  seedOmpl(1);
  ExpertSettings s;
  s.seed_attempts = 1;
  // No path keeps 60 cm from the wall (held for every row, not relaxed to the seed's clearance),
  // and a seed that grazes it (no shortcut margin) leaves Ipopt without a valid iterate.
  // Budgets that never bind keep the outcome independent of the build's speed.
  s.optimizer.safety_distance_m = 0.6;
  s.optimizer.keep_initial_clearance = false;
  s.planner.shortcut_clearance_m = 0;
  s.optimizer.max_cpu_s = 120;
  s.problem_timeout_s = 240;
  ScreenedChecker screen(ur5e());
  screen.setObstacles(wallScene());
  const ExpertResult r = solveExpert(world_, screen, start_, goal_, s, 7);
  ASSERT_EQ(r.status, ExpertStatus::Success) << r.detail;
  // The seed itself, or a blend of it with the optimiser's invalid iterate.
  EXPECT_TRUE(r.source == "seed" || r.source.rfind("blend_", 0) == 0)
      << r.source << ": " << r.detail;
  EXPECT_TRUE(r.detail.find("seed fallback") != std::string::npos ||
              r.detail.find("blend of") != std::string::npos)
      << r.detail;
  // A blend has the optimiser's K; the seed alone is stored at half its spacing.
  const int k = waypointCount(r.seed_simplified, s.optimizer);
  ASSERT_EQ(static_cast<int>(r.path.size()),
            r.source == "seed" ? std::min(s.optimizer.waypoints, 2 * k - 1) : k);
  EXPECT_TRUE(verifyTrajectory(world_, r.path, start_, goal_, s.optimizer.max_step_rad, 0.01).ok);
  EXPECT_LE(pathSmoothness(r.path), s.fallback_max_smoothness);
  EXPECT_LE(pathJerk(r.path), s.fallback_max_jerk);
  EXPECT_EQ(r.screen_rejected, 0);
  // Without the fallback the same problem fails.
  s.seed_fallback = false;
  EXPECT_NE(solveExpert(world_, screen, start_, goal_, s, 7).status, ExpertStatus::Success);
}

TEST_F(ExpertFixture, OmplTriesRestartWithAFreshSeedWithinThePlanningBudget) {
  seedOmpl(1);
  ExpertSettings s;
  s.optimizer.max_cpu_s = 60;
  s.problem_timeout_s = 120;
  // Tries of 1 µs x 2^i find no path through the wall until the schedule has grown (the
  // seed takes tens of µs here): the seed is still found, after restarts.
  s.seed_restart_s = 1e-6;
  const ExpertResult r = solveExpert(world_, start_, goal_, s, 7);
  ASSERT_EQ(r.status, ExpertStatus::Success) << r.detail;
  EXPECT_GT(r.attempts, 3);
  // Planning as a whole stops at seed_attempts x the planner's limit, restarts and all.
  s.planner.time_limit_s = 1e-7;
  s.seed_attempts = 2;
  const ExpertResult none = solveExpert(world_, start_, goal_, s, 7);
  EXPECT_EQ(none.status, ExpertStatus::SeedFailed) << none.detail;
  EXPECT_LE(none.attempts, 2);
}

TEST_F(ExpertFixture, VerificationRejectsBadTrajectories) {
  JointPath straight = resampleUniform({start_, goal_}, 64);
  Verification v = verifyTrajectory(world_, straight, start_, goal_, 0.12, 0.01);
  EXPECT_FALSE(v.ok);
  EXPECT_NE(v.reason.find("collision"), std::string::npos) << v.reason;
  world_.clearObstacles();
  EXPECT_TRUE(verifyTrajectory(world_, straight, start_, goal_, 0.12, 0.01).ok);
  EXPECT_EQ(verifyTrajectory(world_, straight, start_, goal_, 0.01, 0.01).reason,
            "step 1 exceeds the per-step bound");
  JointPath moved = straight;
  moved.back()[0] += 1e-6;
  EXPECT_EQ(verifyTrajectory(world_, moved, start_, goal_, 0.12, 0.01).reason,
            "last waypoint differs from the goal");
}

TEST(PathMetrics, KnownValues) {
  const JointPath p = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(3, 0),
                       Eigen::Vector2d(6, 0)};
  EXPECT_DOUBLE_EQ(pathLength(p), 6.0);
  EXPECT_DOUBLE_EQ(pathSmoothness(p), 1.0);  // second differences 1, 1
  EXPECT_DOUBLE_EQ(pathJerk(p), 0.0);
  EXPECT_EQ(interpolateToMaxStep(p, 0.5).size(), 13u);
  EXPECT_DOUBLE_EQ(maxStep(interpolateToMaxStep(p, 0.5)), 0.5);
  const JointPath r = resampleUniform(p, 7);
  EXPECT_DOUBLE_EQ(r[3][0], 3.0);
  EXPECT_DOUBLE_EQ(r[6][0], 6.0);
}

TEST(ResampleKeepingVertices, KeepsEveryVertexAndSharesStepsByLength) {
  const JointPath p = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(1, 3),
                       Eigen::Vector2d(1, 3.5)};
  // 9 steps over lengths 1, 3, 0.5: one each, the other 6 as 1.33, 4, 0.67 -> 2, 5, 2.
  const JointPath r = expert::resampleKeepingVertices(p, 10);
  ASSERT_EQ(r.size(), 10u);
  EXPECT_EQ(r[0], p[0]);
  EXPECT_EQ(r[2], p[1]);
  EXPECT_EQ(r[7], p[2]);
  EXPECT_EQ(r[9], p[3]);
  EXPECT_DOUBLE_EQ(r[1][0], 0.5);
  EXPECT_DOUBLE_EQ(r[8][1], 3.25);
  // More vertices than waypoints: arc-length resampling.
  EXPECT_EQ(expert::resampleKeepingVertices(p, 3).size(), 3u);
}

class TempShard {
 public:
  TempShard() {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() /
           ("fmp_expert_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
    generator::GenerateSettings g;
    g.spec_path = std::string(FMP_TEST_DATA_DIR) + "/specs/mini_table.json";
    g.scenes = 2;
    g.problems_per_scene = 4;
    g.seed = 3;
    g.scene.points = 64;
    g.out = path();
    generator::generateShard(g, ur5e());
  }
  ~TempShard() { std::filesystem::remove_all(dir_); }
  std::string path() const { return (dir_ / "shard.db").string(); }

 private:
  std::filesystem::path dir_;
};

int64_t count(const std::string& path, const std::string& sql) {
  db::Database db = db::Database::open(path, db::OpenMode::ReadOnly);
  db::Statement st = db.prepare(sql);
  st.step();
  return st.columnInt64(0);
}

TEST(ExpertBatch, FillsEveryProblemOnceAndResumes) {
  TempShard shard;
  BatchSettings s;
  s.db_path = shard.path();
  s.limit = 3;
  const BatchReport first = runExpertBatch(s, ur5e());
  EXPECT_EQ(first.pending, 3);
  EXPECT_EQ(first.processed, 3);
  s.limit = 0;
  s.workers = 2;
  const BatchReport rest = runExpertBatch(s, ur5e());
  EXPECT_EQ(rest.pending, 5);
  EXPECT_EQ(count(s.db_path, "SELECT count(*) FROM trajectories"), 8);
  EXPECT_EQ(count(s.db_path, "SELECT count(DISTINCT problem_id) FROM trajectories"), 8);
  EXPECT_EQ(runExpertBatch(s, ur5e()).pending, 0);
  EXPECT_GE(count(s.db_path, "SELECT count(*) FROM trajectories WHERE status = 'success'"), 6);
  EXPECT_EQ(
      count(s.db_path,
            "SELECT count(*) FROM trajectories WHERE status = 'success' AND waypoints IS NULL"),
      0);
  // Other settings make a separate set of rows.
  s.expert.optimizer.waypoints = 32;
  s.limit = 1;
  EXPECT_EQ(runExpertBatch(s, ur5e()).pending, 1);
  EXPECT_EQ(count(s.db_path, "SELECT count(DISTINCT config_hash) FROM trajectories"), 2);
}

TEST(ExpertBatch, WorkerProcessesAndThreadsStoreTheSameTrajectories) {
  // Budgets that never bind: the rows depend on (settings, problem seed) only, not on which
  // worker, process or thread solved a problem.
  TempShard processes, threads;
  BatchSettings s;
  s.workers = 2;
  s.expert.optimizer.max_cpu_s = 60;
  s.expert.problem_timeout_s = 120;
  s.expert.planner.time_limit_s = 60;
  s.db_path = processes.path();
  const BatchReport a = runExpertBatch(s, ur5e());
  s.db_path = threads.path();
  s.isolation = WorkerIsolation::Threads;
  const BatchReport b = runExpertBatch(s, ur5e());
  EXPECT_EQ(a.processed, 8);
  EXPECT_EQ(b.processed, 8);
  const std::string rows =
      "SELECT group_concat(problem_id || ':' || status || ':' || ifnull(hex(waypoints), '-') || "
      "':' || "
      "json_extract(solver_stats_json, '$.source'), ';') FROM (SELECT * FROM trajectories ORDER BY "
      "problem_id)";
  db::Database da = db::Database::open(processes.path(), db::OpenMode::ReadOnly);
  db::Database dt = db::Database::open(threads.path(), db::OpenMode::ReadOnly);
  db::Statement sa = da.prepare(rows), st = dt.prepare(rows);
  ASSERT_TRUE(sa.step() && st.step());
  EXPECT_EQ(sa.columnText(0), st.columnText(0));
  EXPECT_GE(count(processes.path(), "SELECT count(*) FROM trajectories WHERE status = 'success'"),
            6);
  EXPECT_EQ(count(processes.path(),
                  "SELECT count(*) FROM runs WHERE kind = 'expert' AND status = 'done' AND "
                  "json_extract(settings_json, '$.isolation') = 'processes'"),
            1);
}

TEST(ExpertBatch, KilledJobLosesNoRowsAndDuplicatesNone) {
  TempShard shard;
  const int64_t problems = count(shard.path(), "SELECT count(*) FROM problems");
  BatchSettings s;
  s.db_path = shard.path();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      runExpertBatch(s, ur5e());
    } catch (...) {
    }
    _exit(0);
  }
  // Kill -9 as soon as the first rows are committed.
  for (int i = 0; i < 12000 && count(shard.path(), "SELECT count(*) FROM trajectories") < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  const int64_t before = count(shard.path(), "SELECT count(*) FROM trajectories");
  EXPECT_GE(before, 2);
  const BatchReport resumed = runExpertBatch(s, ur5e());
  EXPECT_EQ(resumed.pending, problems - before);
  EXPECT_EQ(count(shard.path(), "SELECT count(*) FROM trajectories"), problems);
  EXPECT_EQ(count(shard.path(), "SELECT count(DISTINCT problem_id) FROM trajectories"), problems);
  EXPECT_EQ(
      count(shard.path(), "SELECT count(*) FROM runs WHERE kind = 'expert' AND status = 'running'"),
      1);  // the killed one
}

}  // namespace
}  // namespace fmp::expert
