// The planner spec: its stored JSON (byte for byte what eval runs stored before the field list),
// its label read back, and the sweeps of one evaluation.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <tuple>

#include "common/fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/evaluator/metrics.h"
#include "fmp/evaluator/planners.h"

namespace fmp::evaluator {
namespace {

using nlohmann::json;

/// Every member of a spec, to compare two.
auto members(const PlannerSpec& s) {
  return std::make_tuple(s.kind, s.family, s.candidates, s.flow_steps, s.denoise_steps,
                         s.noise_scale, s.selection, s.guide, s.repair, s.goal_completion,
                         s.checker, s.external_name, s.external_settings.dump());
}

void expectSameSpec(const PlannerSpec& a, const PlannerSpec& b, const std::string& what) {
  EXPECT_EQ(members(a), members(b)) << what << ": " << a.label() << " vs " << b.label();
}

using fmp::test::errorMessage;

/// One stored eval run of tests/data/eval/planner_settings_v1.json.
struct StoredRun {
  int eval_run{0};
  std::string planner;
  std::string config_hash;
  json settings;
};

/// The eval runs of the fixture, made before the field list with:
///   fmp suite make --name t --per-family 1 --seed 3 --out s.db
///   M="--model ur5e-fmp --limit 1 --expert-timeout 3 --workers 1"
///   A  fmp eval $M --time-limit 1 --planner rrtc --planner bitstar --planner expert
///        --checker spheres,bullet                                              (runs 1-6)
///   B  fmp eval $M --time-limit 1 --planner fmp-10 --planner fmp --n 1,10 --flow-steps 5,20
///        --noise-scale 1,0.5 --goal-completion both                            (runs 7-22)
///   C  fmp eval $M --time-limit 1 --planner fmp-10+guide --planner fmp-10+opt
///        --planner fmp-10+guide+opt --selection min-cost --checker spheres,bullet (runs 23-28)
///   D  fmp eval $M --time-limit 1 --planner fmp-4+guide --guide-space increments --guide-steps 2
///        --no-early-exit --rollout-steps 40 --safety 0.02 --noise-scale 0.25   (run 29)
///   E  fmp eval $M --planner rrtc --planner rrt --shortcut 5 --max-step 0.1
///        --time-limit 0.5                                                      (runs 30-31)
///   F  fmp eval $M --planner fmp-3+opt --repair-candidates 2 --repair-budget 0.3
///        --noise-scale 0 --diversity 1                                         (runs 32-33)
std::vector<StoredRun> storedRuns() {
  const std::string path = std::string(FMP_TEST_DATA_DIR) + "/eval/planner_settings_v1.json";
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  std::vector<StoredRun> runs;
  for (const json& e : json::parse(in)) {
    runs.push_back({e.at("eval_run").get<int>(), e.at("planner").get<std::string>(),
                    e.at("config_hash").get<std::string>(),
                    json::parse(e.at("settings_json").get<std::string>())});
  }
  return runs;
}

/// The keys of an eval run's settings that are the evaluation's, not the planner's.
const std::vector<std::string> kRunKeys{"suite_hash",     "seed",  "metrics",    "study",
                                        "task_timeout_s", "model", "config_hash"};

json plannerPart(json settings) {
  for (const std::string& k : kRunKeys) settings.erase(k);
  return settings;
}

/// The config hash of an eval run whose planner part is `planner` (as evaluate.cpp forms it).
std::string configHashOf(const json& planner, const json& stored) {
  json js = planner;
  for (const char* k : {"suite_hash", "seed", "metrics", "study", "task_timeout_s"})
    if (stored.contains(k)) js[k] = stored.at(k);
  if (stored.contains("model"))
    js["model"] = {{"file_hash", hashDigits(stored.at("model").at("file_hash"))}};
  return contentHash(js.dump());
}

/// `planner` less the expert settings added since the fixture was made: the expert's own field
/// list owns those (and whether an expert run made before them resumes); this test is about what
/// the planner spec writes around them.
json withoutExpertFieldsAddedSince(json planner) {
  for (const char* added : {"seed_restart_s"}) {
    if (planner.contains("expert")) planner["expert"].erase(added);
  }
  return planner;
}

/// The shared planner settings each fixture call ran with (fmp eval's defaults plus its flags).
PlannerConfig configOfRun(int eval_run) {
  PlannerConfig c;
  c.best_of_n.goal.angle_rad = 15.0 * kDegree;
  c.expert.problem_timeout_s = 3.0;
  c.time_limit_s = 1.0;
  c.max_step_rad = 0.12;
  if (eval_run == 29) {
    c.guidance.waypoint_space = false;
    c.guidance.steps = 2;
    c.policy_early_exit = false;
    c.rollout_steps = 40;
    c.best_of_n.safety_distance_m = 0.02;
  }
  if (eval_run == 30 || eval_run == 31) {
    c.shortcut_iterations = 5;
    c.max_step_rad = 0.1;
    c.time_limit_s = 0.5;
  }
  if (eval_run >= 32) {
    c.repair.candidates = 2;
    c.repair.budget_s = 0.3;
  }
  return c;
}

TEST(PlannerSettings, SpecsWriteTheJsonAndConfigHashesStoredBeforeTheFieldList) {
  const std::vector<StoredRun> runs = storedRuns();
  ASSERT_EQ(runs.size(), 33u);
  for (const StoredRun& run : runs) {
    SCOPED_TRACE("eval run " + std::to_string(run.eval_run) + " " + run.planner);
    ASSERT_EQ(run.settings.at("config_hash"), run.config_hash);
    const PlannerSpec spec = parsePlannerSpec(run.planner);
    EXPECT_EQ(spec.label(), run.planner);
    const json dut =
        withoutExpertFieldsAddedSince(plannerSettingsJson(spec, configOfRun(run.eval_run)));
    EXPECT_EQ(dut.dump(), plannerPart(run.settings).dump());
    EXPECT_EQ(configHashOf(dut, run.settings), run.config_hash);
  }
}

TEST(PlannerSettings, StoredJsonReadsBackToTheSameSpecAndBytes) {
  for (const StoredRun& run : storedRuns()) {
    SCOPED_TRACE("eval run " + std::to_string(run.eval_run) + " " + run.planner);
    const PlannerSettings dut = readPlannerSettings(run.settings, "eval run settings");
    expectSameSpec(dut.spec, parsePlannerSpec(run.planner), run.planner);
    EXPECT_EQ(withoutExpertFieldsAddedSince(plannerSettingsJson(dut.spec, dut.config)).dump(),
              plannerPart(run.settings).dump());
  }
}

TEST(PlannerSettings, ExternalPlannersWriteAndReadTheirOwnFields) {
  PlannerSpec spec;
  spec.kind = "external";
  spec.external_name = "mine";
  spec.candidates = 4;
  spec.selection = Selection::MinCost;
  spec.goal_completion = false;
  spec.checker = CheckerKind::Bullet;
  spec.external_settings = {{"temperature", 0.5}};
  PlannerConfig config;
  config.max_step_rad = 0.1;
  const json j = plannerSettingsJson(spec, config);
  EXPECT_EQ(
      j.dump(),
      "{\"candidates\":4,\"checker\":\"bullet\",\"goal_completion\":false,\"include_self\":"
      "true,\"kind\":\"external\",\"max_step_rad\":0.1,\"motion_resolution_rad\":0.01,"
      "\"name\":\"mine\",\"planner\":\"mine-4@truncated+min-cost@bullet\",\"policy_settings\":"
      "{\"temperature\":0.5},\"reached_goal\":{\"angle_rad\":0.2617993877991494,"
      "\"position_m\":0.05},\"safety_distance_m\":0.01,\"selection\":\"min-cost\"}");
  const PlannerSettings dut = readPlannerSettings(j, "here");
  expectSameSpec(dut.spec, spec, "external");
  EXPECT_EQ(dut.config.max_step_rad, 0.1);
}

TEST(PlannerSettings, AValueOfTheWrongFormIsNamedWithItsPath) {
  json j = plannerSettingsJson(parsePlannerSpec("fmp-10+guide"), PlannerConfig{});
  j["guidance"]["space"] = "sideways";
  EXPECT_EQ(errorMessage([&] { readPlannerSettings(j, "r.db: eval run 3"); }),
            "r.db: eval run 3: /guidance/space: unknown guidance space 'sideways' (waypoints or "
            "increments)");
  j = plannerSettingsJson(parsePlannerSpec("fmp-10"), PlannerConfig{});
  j["candidates"] = "ten";
  EXPECT_EQ(errorMessage([&] { readPlannerSettings(j, "r.db"); }),
            "r.db: /candidates: expected number, got \"ten\"");
}

/// A spec of every label form PlannerSpec::label documents.
std::vector<PlannerSpec> everyLabelForm() {
  std::vector<PlannerSpec> specs;
  // A policy of `family` with N candidates, then `set` applied.
  const auto add = [&specs](const std::string& family, int n,
                            const std::function<void(PlannerSpec&)>& set) {
    PlannerSpec p;
    p.kind = "fmp";
    p.family = family;
    p.candidates = n;
    set(p);
    specs.push_back(p);
  };
  for (const char* family : {"fmp", "dmp", "gmm", "det"}) {
    const int n = std::string(family) == "det" ? 1 : 100;
    add(family, n, [](PlannerSpec&) {});
    add(family, n, [](PlannerSpec& p) { p.noise_scale = 0.5; });
    add(family, n, [](PlannerSpec& p) { p.goal_completion = false; });
    add(family, n, [](PlannerSpec& p) { p.selection = Selection::MinCost; });
    add(family, n, [](PlannerSpec& p) { p.repair = true; });
    add(family, n, [](PlannerSpec& p) { p.checker = CheckerKind::Bullet; });
  }
  add("fmp", 1, [](PlannerSpec& p) { p.flow_steps = 5; });
  add("fmp", 1, [](PlannerSpec& p) {
    p.flow_steps = 5;
    p.noise_scale = 0;
  });
  add("fmp", 100, [](PlannerSpec& p) { p.guide = true; });
  add("fmp", 100, [](PlannerSpec& p) { p.guide = p.repair = true; });
  add("dmp", 100, [](PlannerSpec& p) { p.denoise_steps = 10; });
  // Every part at once, in the label's order.
  add("fmp", 10, [](PlannerSpec& p) {
    p.flow_steps = 5;
    p.noise_scale = 0.25;
    p.goal_completion = false;
    p.selection = Selection::MinCost;
    p.guide = p.repair = true;
    p.checker = CheckerKind::Bullet;
  });
  add("dmp", 7, [](PlannerSpec& p) {
    p.denoise_steps = 20;
    p.noise_scale = 1.5;
    p.goal_completion = false;
    p.selection = Selection::MinCost;
    p.repair = true;
    p.checker = CheckerKind::Bullet;
  });
  for (const char* kind : {"rrtc", "bitstar", "prm", "expert"}) {
    PlannerSpec q;
    q.kind = kind;
    specs.push_back(q);
    q.checker = CheckerKind::Bullet;
    specs.push_back(q);
  }
  return specs;
}

TEST(PlannerSpec, EveryLabelFormParsesBackToItsSpec) {
  const std::vector<PlannerSpec> specs = everyLabelForm();
  std::map<std::string, int> labels;
  for (const PlannerSpec& spec : specs) {
    const std::string label = spec.label();
    ++labels[label];
    expectSameSpec(parsePlannerSpec(label), spec, label);
  }
  EXPECT_EQ(labels.size(), specs.size()) << "two forms share a label";
  EXPECT_EQ(labels.count("fmp-10@fs5@ns0.25@truncated+min-cost+guide+opt@bullet"), 1u);
  EXPECT_EQ(labels.count("dmp-7@ds20@ns1.5@truncated+min-cost+opt@bullet"), 1u);
  expectSameSpec(parsePlannerSpec("fmp"), parsePlannerSpec("fmp-1"), "fmp is fmp-1");
  // The defaults may be spelled out; the label leaves them out.
  EXPECT_EQ(parsePlannerSpec("fmp-10@fs20@ns1+first-valid@spheres").label(), "fmp-10");
  EXPECT_EQ(parsePlannerSpec("rrtc@spheres").label(), "rrtc");
}

TEST(PlannerSpec, ABadLabelIsNamedWithItsBadPart) {
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-10@fsx"); }),
            "--planner fmp-10@fsx: '@fsx': expected @fs<Euler steps>, a positive integer");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-10@ns-1"); }),
            "--planner fmp-10@ns-1: '@ns-1': expected @ns<noise scale>, a number >= 0");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("dmp-10@fs5"); }),
            "--planner dmp-10@fs5: '@fs5': @fs sets the flow head's Euler steps (fmp-N only)");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-10@ds5"); }),
            "--planner fmp-10@ds5: '@ds5': @ds sets the diffusion head's denoising steps (dmp-N "
            "only)");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-10+fast"); }),
            "--planner fmp-10+fast: '+fast': unknown suffix (fmp-N takes @fs<steps>, @ds<steps>, "
            "@ns<scale>, @truncated, +min-cost, +guide, +opt, @bullet)");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-10@bullet+opt"); }),
            "--planner fmp-10@bullet+opt: '+opt' after '@bullet' (a label's parts go once each, "
            "in the order @fs<steps>, @ds<steps>, @ns<scale>, @truncated, +min-cost, +guide, "
            "+opt, @bullet)");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-10+opt+opt"); }),
            "--planner fmp-10+opt+opt: '+opt' after '+opt' (a label's parts go once each, in the "
            "order @fs<steps>, @ds<steps>, @ns<scale>, @truncated, +min-cost, +guide, +opt, "
            "@bullet)");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("rrtc@fs5"); }),
            "--planner rrtc@fs5: '@fs5': unknown suffix (rrtc takes @bullet or @spheres, the "
            "hot-loop checker)");
  EXPECT_EQ(errorMessage([] { parsePlannerSpec("fmp-0"); }),
            "--planner fmp-0: expected fmp-N with N a positive integer (e.g. fmp-1, fmp-100)");
  EXPECT_NE(errorMessage([] { parsePlannerSpec("rrtx"); }).find("--planner rrtx: unknown planner"),
            std::string::npos);
}

TEST(PlannerSweep, ExpandsEachPolicyOverItsOwnDimensionsAndKeepsLabelledParts) {
  const std::vector<PlannerSpec> planners{parsePlannerSpec("rrtc"), parsePlannerSpec("fmp-10"),
                                          parsePlannerSpec("dmp-5"), parsePlannerSpec("det-1")};
  PlannerSweep sweep;
  sweep.candidates = {1, 10};
  sweep.flow_steps = {5, 20};
  sweep.denoise_steps = {10};
  sweep.noise_scales = {1.0, 0.5};
  sweep.goal_completion = {true, false};
  std::vector<std::string> labels;
  for (const PlannerSpec& p : expandSweep(planners, sweep)) labels.push_back(p.label());
  const std::vector<std::string> expected{
      "rrtc",
      // fmp: N x flow steps x noise scale x goal completion, the last fastest.
      "fmp-1@fs5", "fmp-1@fs5@truncated", "fmp-1@fs5@ns0.5", "fmp-1@fs5@ns0.5@truncated", "fmp-1",
      "fmp-1@truncated", "fmp-1@ns0.5", "fmp-1@ns0.5@truncated", "fmp-10@fs5",
      "fmp-10@fs5@truncated", "fmp-10@fs5@ns0.5", "fmp-10@fs5@ns0.5@truncated", "fmp-10",
      "fmp-10@truncated", "fmp-10@ns0.5", "fmp-10@ns0.5@truncated",
      // dmp sweeps its denoising steps, not the flow steps.
      "dmp-1@ds10", "dmp-1@ds10@truncated", "dmp-1@ds10@ns0.5", "dmp-1@ds10@ns0.5@truncated",
      "dmp-10@ds10", "dmp-10@ds10@truncated", "dmp-10@ds10@ns0.5", "dmp-10@ds10@ns0.5@truncated",
      // det stays at N = 1.
      "det-1", "det-1@truncated", "det-1@ns0.5", "det-1@ns0.5@truncated"};
  EXPECT_EQ(labels, expected);

  // No sweep: each planner as labelled, a repeated label once.
  const std::vector<PlannerSpec> same = expandSweep(
      {parsePlannerSpec("fmp-10@fs5@truncated@bullet"),
       parsePlannerSpec("fmp-10@fs5@truncated@bullet"), parsePlannerSpec("rrtc@bullet")},
      {});
  ASSERT_EQ(same.size(), 2u);
  EXPECT_EQ(same[0].label(), "fmp-10@fs5@truncated@bullet");
  EXPECT_EQ(same[1].label(), "rrtc@bullet");

  // Checkers and the selection rule apply to every planner they can.
  PlannerSweep checkers;
  checkers.checkers = {CheckerKind::Spheres, CheckerKind::Bullet};
  checkers.selections = {Selection::MinCost};
  labels.clear();
  for (const PlannerSpec& p :
       expandSweep({parsePlannerSpec("expert"), parsePlannerSpec("fmp-10+guide")}, checkers))
    labels.push_back(p.label());
  EXPECT_EQ(labels, (std::vector<std::string>{"expert", "expert@bullet", "fmp-10+min-cost+guide",
                                              "fmp-10+min-cost+guide@bullet"}));
}

}  // namespace
}  // namespace fmp::evaluator
