// Beyond best-of-N: the guidance cost's gradient, and optimiser repair of a colliding candidate.
#include "fmp/evaluator/guidance.h"

#include <gtest/gtest.h>

#include <functional>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/evaluator/planners.h"
#include "fmp/expert/expert.h"

namespace fmp::evaluator {
namespace {

using test::goal;
using test::line;
using test::start;

/// Configurations on the straight start → goal line, some of them near or in the wall.
Eigen::MatrixXd nearWall() {
  const JointPath p = line(start(), goal(), 24);
  Eigen::MatrixXd q(static_cast<Eigen::Index>(p.size()), 6);
  for (size_t i = 0; i < p.size(); ++i) q.row(static_cast<Eigen::Index>(i)) = p[i].transpose();
  return q;
}

TEST(ClearanceCost, GradientMatchesFiniteDifferences) {
  ScreenedChecker screen(test::ur5e());
  screen.setObstacles(test::wallScene());
  const Eigen::MatrixXd q = nearWall();
  const double safety = 0.05;
  Eigen::MatrixXd grad;
  const double c = clearanceCost(screen, q, safety, true, &grad);
  ASSERT_GT(c, 0.0);  // the line crosses the wall
  EXPECT_DOUBLE_EQ(clearanceCost(screen, q, safety, true, nullptr), c);
  int compared = 0;
  const double h = 1e-6;
  for (Eigen::Index r = 0; r < q.rows(); ++r) {
    if (grad.row(r).norm() == 0) continue;
    // Inside the wall a sphere's nearest face can switch under a 1e-6 step (a kink of the
    // distance); outside, the box distance is smooth.
    if (screen.spheres().sceneDistance(q.row(r).transpose(), 0.1).distance_m < 0.002) continue;
    for (int j = 0; j < 6; ++j) {
      Eigen::MatrixXd plus = q.row(r), minus = q.row(r);
      plus(0, j) += h;
      minus(0, j) -= h;
      const double fd = (clearanceCost(screen, plus, safety, true, nullptr) -
                         clearanceCost(screen, minus, safety, true, nullptr)) /
                        (2 * h);
      EXPECT_NEAR(grad(r, j), fd, 1e-4 + 1e-3 * std::abs(fd)) << "row " << r << " joint " << j;
      ++compared;
    }
  }
  EXPECT_GT(compared, 12);
  // Far from everything: no cost, no gradient.
  Eigen::MatrixXd far = start().transpose();
  EXPECT_EQ(clearanceCost(screen, far, 0.01, false, &grad), 0.0);
  EXPECT_EQ(grad.norm(), 0.0);
}

TEST(ClearanceCost, AStepAgainstTheGradientGainsClearance) {
  ScreenedChecker screen(test::ur5e());
  screen.setObstacles(test::wallScene());
  const Eigen::MatrixXd q = nearWall();
  Eigen::MatrixXd grad;
  const double before = clearanceCost(screen, q, 0.05, false, &grad);
  const Eigen::MatrixXd moved = q - 0.02 * grad;
  EXPECT_LT(clearanceCost(screen, moved, 0.05, false, nullptr), before);
  double least_before = 1, least_after = 1;
  for (Eigen::Index r = 0; r < q.rows(); ++r) {
    least_before = std::min(least_before,
                            screen.spheres().sceneDistance(q.row(r).transpose(), 0.1).distance_m);
    least_after = std::min(
        least_after, screen.spheres().sceneDistance(moved.row(r).transpose(), 0.1).distance_m);
  }
  EXPECT_GT(least_after, least_before);
}

TEST(RepairCandidates, ACollidingCandidateBecomesAVerifiedPath) {
  CollisionWorld judge(test::ur5e());
  judge.setObstacles(test::wallScene());
  ScreenedChecker screen(test::ur5e());
  screen.setObstacles(test::wallScene());
  // Through the wall, and stopping short of the goal configuration: the repair joins it.
  JointPath through = line(start(), goal(), 40);
  through.pop_back();
  ASSERT_FALSE(expert::verifyTrajectory(judge, through, start(), through.back(), 0.12, 0.01).ok);
  const JointPath misses = line(start(), start() + Eigen::VectorXd::Constant(6, 0.05), 4);
  BestOfNSettings selection;
  RepairSettings settings;
  settings.budget_s = 30;  // generous: the outcome must not depend on the build's speed
  const RepairOutcome r =
      repairCandidates(judge, screen, {misses, through}, test::tipPose(goal()), goal(), selection,
                       settings, expert::OptimizerSettings{}, 0.12);
  EXPECT_EQ(r.eligible, 1);  // `misses` never reaches the goal
  ASSERT_TRUE(r.repaired) << r.detail;
  EXPECT_EQ(r.candidate, 1);
  EXPECT_EQ(r.tried, 1);
  EXPECT_TRUE(expert::verifyTrajectory(judge, r.path, start(), goal(), 0.12, 0.01).ok);
  EXPECT_EQ(r.path.back(), goal());
  // Nothing reaches the goal: nothing to repair, and it says so.
  const RepairOutcome none =
      repairCandidates(judge, screen, {misses}, test::tipPose(goal()), goal(), selection, settings,
                       expert::OptimizerSettings{}, 0.12);
  EXPECT_FALSE(none.repaired);
  EXPECT_EQ(none.detail, "no candidate reaches the goal");
}

}  // namespace
}  // namespace fmp::evaluator

namespace fmp::evaluator {
namespace {

TEST(PlannerSpec, GuideAndOptSuffixesParseLabelAndEnterTheSettings) {
  const PlannerSpec both = parsePlannerSpec("fmp-100+guide+opt");
  EXPECT_TRUE(both.isPolicy());
  EXPECT_EQ(both.candidates, 100);
  EXPECT_TRUE(both.guide);
  EXPECT_TRUE(both.repair);
  EXPECT_EQ(both.label(), "fmp-100+guide+opt");
  EXPECT_EQ(parsePlannerSpec("fmp-10+opt").label(), "fmp-10+opt");
  EXPECT_EQ(parsePlannerSpec("fmp-10+guide").label(), "fmp-10+guide");
  const PlannerSpec plain = parsePlannerSpec("fmp-100");
  EXPECT_FALSE(plain.guide || plain.repair);
  PlannerConfig config;
  const nlohmann::json j = plannerSettingsJson(both, config);
  EXPECT_EQ(j.at("guidance").at("steps"), config.guidance.steps);
  EXPECT_EQ(j.at("guidance").at("space"), "waypoints");
  EXPECT_EQ(j.at("repair").at("budget_s"), config.repair.budget_s);
  EXPECT_FALSE(plannerSettingsJson(plain, config).contains("guidance"));
  try {
    parsePlannerSpec("fmp-100+opt+guide");
    FAIL() << "a suffix out of order was taken";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "--planner fmp-100+opt+guide: '+guide' after '+opt' (a label's parts go once "
                 "each, in the order @fs<steps>, @ds<steps>, @ns<scale>, @truncated, +min-cost, "
                 "+guide, +opt, @bullet)");
  }
}

TEST(PlannerSpec, AblationFamiliesParseLabelAndMustMatchTheModelsHead) {
  const PlannerSpec dmp = parsePlannerSpec("dmp-100");
  EXPECT_TRUE(dmp.isPolicy());
  EXPECT_EQ(dmp.family, "dmp");
  EXPECT_EQ(dmp.candidates, 100);
  PlannerSpec ddim = dmp;
  ddim.denoise_steps = 10;
  ddim.flow_steps = 5;  // not dmp's: left out of its label
  EXPECT_EQ(ddim.label(), "dmp-100@ds10");
  EXPECT_EQ(parsePlannerSpec("gmm-50+opt").label(), "gmm-50+opt");
  EXPECT_EQ(parsePlannerSpec("det-1").label(), "det-1");
  PlannerConfig config;
  EXPECT_EQ(plannerSettingsJson(ddim, config).at("family"), "dmp");
  EXPECT_EQ(plannerSettingsJson(ddim, config).at("denoise_steps"), 10);
  // fmp's settings (and so the config hash of older fmp runs) have no family key.
  EXPECT_FALSE(plannerSettingsJson(parsePlannerSpec("fmp-100"), config).contains("family"));
  EXPECT_EQ(headOfFamily("dmp"), "diffusion");
  EXPECT_EQ(headOfFamily("det"), "regression");
  EXPECT_NO_THROW(checkModelHead(dmp, "diffusion", "m.pt"));
  EXPECT_NO_THROW(checkModelHead(parsePlannerSpec("rrtc"), "diffusion", "m.pt"));  // not a policy

  EXPECT_EQ(fmp::test::errorMessage([&] { checkModelHead(dmp, "gmm", "m.pt"); }),
            "--planner dmp-100 samples a diffusion head, but m.pt has a gmm head (use gmm-N with "
            "this model)");
  EXPECT_EQ(fmp::test::errorMessage([] { parsePlannerSpec("det-10"); }),
            "--planner det-10: the regression head is deterministic, so its N candidates would be "
            "one path N times and best-of-N "
            "has nothing to choose (use det-1)");
  EXPECT_EQ(fmp::test::errorMessage([] { parsePlannerSpec("gmm-10+guide"); }),
            "--planner gmm-10+guide: +guide steers the flow head's Euler steps (fmp-N+guide only)");
  EXPECT_EQ(fmp::test::errorMessage([] { parsePlannerSpec("dmp-x"); }),
            "--planner dmp-x: expected dmp-N with N a positive integer (e.g. dmp-1, dmp-100)");
}

TEST(PlannerSpec, NoiseScaleEntersTheLabelAndTheSettings) {
  PlannerSpec p = parsePlannerSpec("fmp-1");
  PlannerConfig config;
  EXPECT_EQ(p.label(), "fmp-1");
  EXPECT_EQ(plannerSettingsJson(p, config).at("noise_scale"), 1.0);
  p.noise_scale = 0.0;
  EXPECT_EQ(p.label(), "fmp-1@ns0");
  p.noise_scale = 0.25;
  p.flow_steps = 5;
  EXPECT_EQ(p.label(), "fmp-1@fs5@ns0.25");
  EXPECT_EQ(plannerSettingsJson(p, config).at("noise_scale"), 0.25);
}

}  // namespace
}  // namespace fmp::evaluator
