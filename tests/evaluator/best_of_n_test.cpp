// Best-of-N selection on hand-made candidate sets: through the wall, missing the goal, valid.
#include "fmp/evaluator/best_of_n.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fixtures.h"
#include "fmp/evaluator/diversity.h"
#include "fmp/evaluator/planners.h"
#include "fmp/expert/planner.h"

namespace fmp::evaluator {
namespace {

using test::goal;
using test::line;
using test::start;

class BestOfNTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_.setObstacles(test::wallScene());
    goal_pose_ = test::tipPose(goal());
    through_ = line(start(), goal(), 40);  // reaches the goal, crosses the wall
    Eigen::VectorXd elsewhere = start();
    elsewhere[1] -= 0.4;
    misses_ = line(start(), elsewhere, 10);  // free, ends far from the goal
    // A valid detour: an RRT-Connect path (seeded), densified to a small step.
    static JointPath valid = [this] {
      expert::seedOmpl(1);
      expert::PlannerSettings ps;
      ps.seed = 11;
      ps.shortcut_iterations = 0;
      const expert::PlanResult r = expert::planPath(world_, start(), goal(), ps);
      EXPECT_EQ(r.status, expert::PlanStatus::Solved);
      return interpolateToMaxStep(r.raw, 0.05);
    }();
    valid_ = valid;
    // δ_safe below the valid path's clearance so its cost is 0.
    double clearance = 1.0;
    for (const Eigen::VectorXd& q : valid_)
      clearance = std::min(clearance, world_.sceneDistance(q, 0.1).distance_m);
    ASSERT_GT(clearance, 1e-4);
    settings_.safety_distance_m = std::min(0.01, clearance / 2);
  }

  CollisionWorld world_{test::ur5e()};
  Eigen::Isometry3d goal_pose_;
  JointPath through_, misses_, valid_;
  BestOfNSettings settings_;
};

TEST_F(BestOfNTest, FirstValidPicksTheValidCandidateAfterCheckingThree) {
  const BestOfNResult r = selectBestOfN(world_, {through_, misses_, valid_}, goal_pose_, settings_);
  EXPECT_EQ(r.chosen, 2);
  EXPECT_TRUE(r.satisfied);
  EXPECT_EQ(r.candidates_checked, 3);
  ASSERT_EQ(r.checks.size(), 3u);
  // Through the wall: reaches the goal at its last waypoint, rejected at its first costly one.
  // Within 5 cm one step before its end (truncated there).
  EXPECT_GT(r.checks[0].goal_waypoint, 30);
  EXPECT_LE(r.checks[0].goal_waypoint, 40);
  EXPECT_EQ(r.checks[0].cost, 1);
  EXPECT_FALSE(r.checks[0].cost_exact);
  EXPECT_LT(r.checks[0].configurations_checked, 40);  // early exit inside the candidate
  // Missing the goal: never collision-checked.
  EXPECT_EQ(r.checks[1].goal_waypoint, -1);
  EXPECT_EQ(r.checks[1].cost, -1);
  EXPECT_EQ(r.checks[1].configurations_checked, 0);
  EXPECT_EQ(r.checks[2].cost, 0);
  EXPECT_EQ(r.configurations_checked,
            r.checks[0].configurations_checked + r.checks[2].configurations_checked);
  // The returned path ends at the first waypoint that reaches the goal.
  ASSERT_EQ(static_cast<int>(r.path.size()), r.checks[2].goal_waypoint + 1);
  const PathMetrics m = measurePath(world_, r.path, goal_pose_, MetricSettings{});
  EXPECT_TRUE(m.success()) << m.failure;
}

TEST_F(BestOfNTest, EarlyExitStopsAtTheFirstValidCandidate) {
  const BestOfNResult r = selectBestOfN(world_, {valid_, through_, misses_}, goal_pose_, settings_);
  EXPECT_EQ(r.chosen, 0);
  EXPECT_EQ(r.candidates_checked, 1);
  EXPECT_EQ(r.checks.size(), 1u);
}

TEST_F(BestOfNTest, CandidatesAreTruncatedWhereTheyFirstReachTheGoal) {
  JointPath overshoot = valid_;
  Eigen::VectorXd beyond = goal();
  beyond[0] += 0.6;
  for (const Eigen::VectorXd& q : line(goal(), beyond, 6)) overshoot.push_back(q);
  const BestOfNResult r = selectBestOfN(world_, {overshoot}, goal_pose_, settings_);
  ASSERT_TRUE(r.satisfied);
  EXPECT_LT(r.path.size(), overshoot.size());
  EXPECT_EQ(static_cast<int>(r.path.size()), r.checks[0].goal_waypoint + 1);
  EXPECT_LE(goalError(test::tipPose(r.path.back()), goal_pose_).position_m, 0.05);
}

TEST_F(BestOfNTest, MinCostCountsEveryCostlyWaypoint) {
  settings_.selection = Selection::MinCost;
  const BestOfNResult r = selectBestOfN(world_, {through_, misses_, valid_}, goal_pose_, settings_);
  EXPECT_EQ(r.chosen, 2);
  EXPECT_EQ(r.candidates_checked, 3);
  int expected = 0;
  const size_t g = static_cast<size_t>(r.checks[0].goal_waypoint);
  for (size_t t = 1; t <= g; ++t) {
    if (world_.sceneDistance(through_[t], settings_.safety_distance_m).distance_m <
            settings_.safety_distance_m ||
        world_.inSelfCollision(through_[t])) {
      ++expected;
    }
  }
  EXPECT_GT(expected, 1);
  EXPECT_EQ(r.checks[0].cost, expected);
  EXPECT_TRUE(r.checks[0].cost_exact);
  EXPECT_EQ(r.checks[1].cost, 0);  // free, but it misses the goal
  EXPECT_EQ(r.checks[0].configurations_checked,
            static_cast<int>(g));  // waypoints 1..g, no early exit
}

TEST_F(BestOfNTest, WithoutAValidCandidateTheGoalReachingOneIsReturnedUnsatisfied) {
  const BestOfNResult r = selectBestOfN(world_, {misses_, through_}, goal_pose_, settings_);
  EXPECT_FALSE(r.satisfied);
  EXPECT_EQ(r.chosen, 1);
  EXPECT_EQ(r.candidates_checked, 2);
  EXPECT_FALSE(measurePath(world_, r.path, goal_pose_, MetricSettings{}).collision_free);
  // A waypoint outside the joint limits is costly without a distance query.
  JointPath wild = valid_;
  wild[3][1] = 9.0;
  const BestOfNResult w = selectBestOfN(world_, {wild}, goal_pose_, settings_);
  EXPECT_FALSE(w.satisfied);
  EXPECT_EQ(w.checks[0].cost, 1);
  EXPECT_EQ(selectBestOfN(world_, {}, goal_pose_, settings_).chosen, -1);
}

TEST_F(BestOfNTest, APassedDeadlineStopsBeforeTheNextCandidate) {
  // Already passed: nothing is examined, nothing is chosen.
  const BestOfNResult none = selectBestOfN(world_, {through_, misses_, valid_}, goal_pose_,
                                           settings_, Deadline::after(0.0));
  EXPECT_TRUE(none.stopped_at_deadline);
  EXPECT_EQ(none.candidates_checked, 0);
  EXPECT_EQ(none.chosen, -1);
  EXPECT_FALSE(none.satisfied);
  EXPECT_TRUE(none.path.empty());
  // Far away: the same choice as without one.
  const BestOfNResult all = selectBestOfN(world_, {through_, misses_, valid_}, goal_pose_,
                                          settings_, Deadline::after(3600.0));
  EXPECT_FALSE(all.stopped_at_deadline);
  EXPECT_EQ(all.chosen, 2);
  EXPECT_TRUE(all.satisfied);
}

TEST(DeadlineTest, SetPassedRemainingAndEarliest) {
  const Deadline never;
  EXPECT_FALSE(never.set());
  EXPECT_FALSE(never.passed());
  EXPECT_TRUE(std::isinf(never.remainingS()));
  EXPECT_FALSE(Deadline::after(1e12).set());  // past the clock's range: never
  const Deadline soon = Deadline::after(100.0);
  EXPECT_TRUE(soon.set());
  EXPECT_FALSE(soon.passed());
  EXPECT_GT(soon.remainingS(), 99.0);
  EXPECT_LE(soon.remainingS(), 100.0);
  const Deadline past = Deadline::after(-1.0);
  EXPECT_TRUE(past.passed());
  EXPECT_EQ(past.remainingS(), 0.0);
  EXPECT_EQ(soon.earliest(past).at(), past.at());
  EXPECT_EQ(never.earliest(soon).at(), soon.at());
}

TEST_F(BestOfNTest, DiversityOfKnownOffsetsAndCounts) {
  JointPath shifted = valid_;
  Eigen::VectorXd d = Eigen::VectorXd::Zero(6);
  d[5] = 0.3;  // wrist roll: the tip position barely moves
  for (Eigen::VectorXd& q : shifted) q += d;
  const DiversityResult r = measureDiversity(world_, {valid_, shifted}, goal_pose_, settings_);
  EXPECT_EQ(r.candidates, 2);
  EXPECT_EQ(r.joint_rad.n, 1);
  EXPECT_NEAR(r.joint_rad.mean, 0.3, 1e-12);
  EXPECT_NEAR(r.joint_rad.std, 0.0, 1e-12);
  const DiversityResult three =
      measureDiversity(world_, {valid_, through_, misses_}, goal_pose_, settings_);
  EXPECT_EQ(three.joint_rad.n, 3);
  EXPECT_EQ(three.goal_reaching, 2);
  EXPECT_EQ(three.collision_free, 2);  // valid and misses
  EXPECT_EQ(three.both, 1);
  EXPECT_GT(three.ee_m.mean, 0.0);
}

}  // namespace
}  // namespace fmp::evaluator

namespace fmp::evaluator {
namespace {

TEST(GoalCompletion, AFreeSegmentJoinsTheGoalAtTheDatasetStepAndABlockedOneLeavesThePath) {
  CollisionWorld world(test::ur5e());
  world.setObstacles(test::wallScene());
  // Near the goal, on its side of the wall: joined, ending exactly at the goal configuration.
  Eigen::VectorXd near = test::goal();
  near[0] -= 0.3;
  JointPath path = {near};
  EXPECT_EQ(completeToGoal(world, path, test::goal(), 0.12, 0.01), "joined");
  EXPECT_EQ(path.back(), test::goal());
  EXPECT_EQ(path.size(), 4u);  // 0.3 rad at 0.12 rad per step: 3 steps
  EXPECT_LE(maxStep(path), 0.12 + 1e-12);
  // Already there: nothing to add.
  EXPECT_EQ(completeToGoal(world, path, test::goal(), 0.12, 0.01), "at_goal");
  EXPECT_EQ(path.size(), 4u);
  // From the start's side of the wall the straight segment crosses it: unchanged.
  JointPath blocked = {test::start()};
  EXPECT_EQ(completeToGoal(world, blocked, test::goal(), 0.12, 0.01), "segment_in_collision");
  EXPECT_EQ(blocked.size(), 1u);
}

}  // namespace
}  // namespace fmp::evaluator
