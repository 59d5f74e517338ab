// `fmp suite make`, `fmp eval` and `fmp report`: held-out evaluation.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/evaluator/evaluate.h"
#include "fmp/evaluator/report.h"
#include "fmp/evaluator/suite.h"
#include "parse.h"
#include "stored_robot.h"

namespace fmp::cli {
namespace {

std::vector<int> parseInts(const std::string& option, const std::string& text) {
  std::vector<int> out;
  for (double v : parseNumbers(option, text)) {
    if (v < 1 || v != static_cast<double>(static_cast<int>(v))) {
      throw Error(option + " " + text + ": expected positive integers");
    }
    out.push_back(static_cast<int>(v));
  }
  return out;
}

std::vector<double> parseNonNegativeDoubles(const std::string& option, const std::string& text) {
  std::vector<double> out = parseNumbers(option, text);
  for (double v : out) {
    if (!(v >= 0)) throw Error(option + " " + text + ": expected numbers >= 0");
  }
  return out;
}

void addSuiteCommand(CLI::App& app, Action& action) {
  auto s = std::make_shared<evaluator::SuiteSettings>();
  s->specs_dir = (sourceDir() / "scenes" / "heldout").string();
  auto urdf = std::make_shared<std::string>();
  auto families = std::make_shared<std::vector<std::string>>();
  CLI::App* suite =
      app.add_subcommand("suite", "Held-out suites: fixed, hashed, immutable problem sets");
  suite->require_subcommand(1);
  CLI::App* cmd = suite->add_subcommand(
      "make", "Generate a held-out suite from scenes/heldout/ (or from problems already in --out)");
  cmd->add_option("--name", s->name, "Suite name, e.g. heldout-v1")->required();
  cmd->add_option("--out", s->out, "Suite database (created if missing; generation resumes)")
      ->required();
  cmd->add_option("--per-family", s->per_family,
                  "Problems per family (with --existing: at most, 0 = all)")
      ->capture_default_str();
  cmd->add_option("--seed", s->seed, "Generation seed (fixed seeds make the same suite, same hash)")
      ->capture_default_str();
  cmd->add_option(
      "--family", *families,
      "Families (default: tabletop box bins shelf1 shelf2 shelf3; with --existing: all)");
  cmd->add_option("--specs", s->specs_dir, "Folder of held-out specs <family>.json")
      ->capture_default_str();
  cmd->add_option("--problems-per-scene", s->problems_per_scene, "Problems per generated scene")
      ->capture_default_str();
  cmd->add_option("--points", s->scene.points, "Scene point-cloud size")->capture_default_str();
  cmd->add_flag("--existing", s->from_existing,
                "Make the suite from problems already in --out (e.g. fmp import moveit)");
  cmd->add_option("--split", s->split, "With --existing: the problems' split")
      ->capture_default_str();
  addRobotNameOption(
      *cmd,
      cmd->add_option(
          "--urdf", *urdf,
          "Robot URDF (default: fmp's UR5e; with --existing, the robot the problems store)"),
      *urdf);
  cmd->callback([&action, s, urdf, families] {
    action = [s, urdf, families] {
      if (!families->empty()) {
        s->families = *families;
      } else if (s->from_existing) {
        s->families.clear();
      }
      const RobotModel robot =
          s->from_existing && urdf->empty() && std::filesystem::exists(s->out)
              ? robotFor("", s->out)
              : RobotModel::fromUrdfFile(urdf->empty() ? std::string(FMP_DEFAULT_URDF) : *urdf);
      const evaluator::SuiteInfo info =
          evaluator::makeSuite(*s, robot, [](const std::string& family, int have, int want) {
            spdlog::info("{}: {} of {} problems", family, std::min(have, want), want);
          });
      std::cout << s->out << ": suite '" << info.name << "' "
                << (info.created ? "made" : "already present, unchanged") << ": "
                << info.problem_count << " problems, hash " << info.hash << "\n";
      for (const auto& [family, n] : info.families)
        std::cout << "  " << family << ": " << n << "\n";
      return 0;
    };
  });
}

void addEvalCommand(CLI::App& app, Action& action) {
  auto s = std::make_shared<evaluator::EvalSettings>();
  auto urdf = std::make_shared<std::string>();
  auto planners = std::make_shared<std::vector<std::string>>();
  auto ns = std::make_shared<std::string>();
  auto flow_steps = std::make_shared<std::string>();
  auto denoise_steps = std::make_shared<std::string>();
  auto noise_scales = std::make_shared<std::string>();
  auto link_meshes = std::make_shared<std::string>("pieces");
  auto selection = std::make_shared<std::string>("first-valid");
  auto goal_deg = std::make_shared<double>(15.0);
  auto checkers = std::make_shared<std::string>("spheres");
  auto guide_space = std::make_shared<std::string>("waypoints");
  auto goal_completion = std::make_shared<std::string>("on");
  s->metrics.max_step_rad = 0;  // auto: the model's step bound, else 0.12
  CLI::App* cmd = app.add_subcommand(
      "eval", "Evaluate planners on a held-out suite; results into an SQLite file (resumable)");
  cmd->add_option("--suite", s->suite_path, "Suite database (fmp suite make)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--suite-name", s->suite, "Suite name or hash within it (default: the only one)");
  cmd->add_option(
         "--planner", *planners,
         "fmp-N (N = 1 is FMP-1; fmp-N+guide, fmp-N+opt, fmp-N+guide+opt: clearance guidance, "
         "optimiser repair), dmp-N, gmm-N, det-1 (the diffusion, mixture and regression heads: the "
         "model's head must match), rrtc, bitstar, expert, or another OMPL planner, each with the "
         "parts of the labels fmp eval writes (fmp-10@fs5@truncated+min-cost, rrtc@bullet; a "
         "sweep option that is given overrides the label's part); repeatable")
      ->required();
  cmd->add_option("--model", s->planner.model_path,
                  "Trained policy for the fmp planners: a file from fmp train, or a shipped "
                  "model's name (models/: ur5e-fmp, panda-fmp)");
  cmd->add_option("--results", s->results_path,
                  "Results database (gets a copy of the suite; default: the suite file)");
  auto isolation = std::make_shared<std::string>("processes");
  addWorkerOptions(*cmd, s->workers, *isolation, s->hard_deadline_s, "task", "--task-timeout",
                   "--task-timeout + 10 % (at least 1 s); the task is then recorded as timeout");
  cmd->add_option("--n", *ns,
                  "Best-of-N sweep, e.g. 1,10,50,100,200: one result set per N for each fmp, dmp "
                  "and gmm planner (det stays 1)");
  cmd->add_option("--flow-steps", *flow_steps,
                  "fmp planners: flow-step sweep, e.g. 5,10,20,50,90 (default 20)");
  cmd->add_option("--denoise-steps", *denoise_steps,
                  "dmp planners: denoising-step sweep, e.g. 5,10,20,100: the model's DDPM steps "
                  "sample DDPM, fewer DDIM "
                  "(default: the model's DDPM steps; labels @ds10)");
  cmd->add_option("--noise-scale", *noise_scales,
                  "fmp planners: standard deviation of the flow's initial noise (temperature), or "
                  "a sweep, e.g. "
                  "1,0.5,0 (default 1; labels @ns0.5)");
  cmd->add_option("--selection", *selection, "Best-of-N rule: first-valid (Alg. 3) or min-cost")
      ->capture_default_str();
  cmd->add_option("--safety", s->planner.best_of_n.safety_distance_m,
                  "δ_safe of the best-of-N cost (m)")
      ->capture_default_str();
  cmd->add_option(
         "--guide-steps", s->planner.guidance.steps,
         "fmp-N+guide: last Euler steps of each policy call that follow the clearance gradient (k)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--guide-weight", s->planner.guidance.weight,
                  "fmp-N+guide: step λ along −∇ Σ hinge(δ − d) (rad² per m)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--goal-completion", *goal_completion,
                  "fmp-N: join the chosen path's end to the goal configuration when that segment "
                  "is free (on), keep "
                  "it truncated where it reaches the goal region (off: the paper's protocol, "
                  "labels @truncated), or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off", "both"}));
  cmd->add_option("--guide-space", *guide_space,
                  "fmp-N+guide: descend in the waypoints or in the increments")
      ->capture_default_str()
      ->check(CLI::IsMember({"waypoints", "increments"}));
  cmd->add_option("--guide-safety", s->planner.guidance.safety_distance_m,
                  "fmp-N+guide: δ of the guidance cost (m)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--repair-candidates", s->planner.repair.candidates,
                  "fmp-N+opt: goal-reaching candidates of least cost handed to the optimiser")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--repair-budget", s->planner.repair.budget_s,
                  "fmp-N+opt: time for all repairs of one task (s), counted in T")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-early-exit{false}", s->planner.policy_early_exit,
                "fmp-N: roll every candidate out to T even after it reached the goal pose (to "
                "measure what the early exit saves; the chosen paths are the same)");
  cmd->add_option("--rollout-steps", s->planner.rollout_steps,
                  "Policy roll-out length T (0 = the model's)")
      ->capture_default_str();
  cmd->add_option("--device", s->planner.device, "Policy device: cpu or cuda")
      ->capture_default_str();
  cmd->add_option("--time-limit", s->planner.time_limit_s, "OMPL planners' time limit (s)")
      ->capture_default_str();
  cmd->add_option("--shortcut", s->planner.shortcut_iterations,
                  "OMPL shortcut iterations (0 = raw planner paths)")
      ->capture_default_str();
  cmd->add_option("--expert-timeout", s->planner.expert.problem_timeout_s,
                  "expert planner: time budget per task (s)")
      ->capture_default_str();
  cmd->add_option(
         "--max-step", s->metrics.max_step_rad,
         "Dataset step (rad) paths are interpolated to before C, S, J (0 = the model's, else 0.12)")
      ->capture_default_str();
  cmd->add_option("--goal-position", s->metrics.goal.position_m, "SR position tolerance (m)")
      ->capture_default_str();
  cmd->add_option("--goal-angle", *goal_deg, "SR (and strict SR) orientation tolerance (deg)")
      ->capture_default_str();
  cmd->add_option("--resolution", s->metrics.resolution_rad, "Segment collision-check step (rad)")
      ->capture_default_str();
  cmd->add_option("--task-timeout", s->task_timeout_s,
                  "A task slower than this (s) is stopped (OMPL, Ipopt, the policy and best-of-N "
                  "look at it between their steps) and recorded as timeout")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", s->seed, "Eval seed; task seeds derive from (seed, problem id)")
      ->capture_default_str();
  cmd->add_option("--limit", s->limit, "At most N pending tasks per planner this call (0 = all)")
      ->capture_default_str();
  cmd->add_option(
         "--error-attempts", s->error_attempts,
         "A task whose row is `error` runs again on a later call until it has failed this often")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--retry-errors", s->retry_errors,
                "Rerun every task whose row is `error`, however often it failed");
  cmd->add_option("--diversity", s->diversity_queries,
                  "Also run the diversity study on K queries (one per family first)")
      ->capture_default_str();
  cmd->add_flag("--diversity-only", s->diversity_only, "Only the diversity study");
  cmd->add_option("--torch-threads", s->torch_threads,
                  "Torch intra-op threads (0 = cores / workers)")
      ->capture_default_str();
  cmd->add_option("--checker", *checkers,
                  "Hot-loop checker(s) for OMPL, the expert and the best-of-N screen: spheres, "
                  "bullet, or both "
                  "(spheres,bullet: one result set each, labelled e.g. rrtc and rrtc@bullet); SR "
                  "is always Bullet's")
      ->capture_default_str();
  cmd->add_option("--urdf", *urdf,
                  "Robot URDF (default: the robot the suite stores; given, it must be that robot)");
  cmd->add_option("--link-meshes", *link_meshes,
                  "Robot link meshes: convex pieces where a mesh is concave (pieces), or one "
                  "convex hull per mesh (hull)")
      ->capture_default_str()
      ->check(CLI::IsMember({"pieces", "hull"}));
  cmd->callback([&action, cmd, s, urdf, planners, ns, flow_steps, denoise_steps, selection,
                 goal_deg, checkers, isolation, guide_space, goal_completion, noise_scales,
                 link_meshes] {
    // The options that override a label's own part only when given.
    struct Given {
      bool checker, selection, goal_completion;
    };
    const auto given =
        std::make_shared<Given>(Given{cmd->count("--checker") > 0, cmd->count("--selection") > 0,
                                      cmd->count("--goal-completion") > 0});
    action = [s, urdf, planners, ns, flow_steps, denoise_steps, noise_scales, link_meshes,
              selection, goal_deg, checkers, isolation, guide_space, goal_completion, given] {
      s->planner.guidance.waypoint_space = *guide_space == "waypoints";
      s->isolation = parseWorkerIsolation(*isolation);
      // A sweep left unset keeps what each --planner label says (e.g. rrtc@bullet, fmp-10@fs5).
      evaluator::PlannerSweep sweep;
      if (given->checker) {
        for (const std::string& name : splitList(*checkers))
          sweep.checkers.push_back(parseCheckerKind(name));
        if (sweep.checkers.empty())
          throw Error("--checker: expected spheres, bullet or spheres,bullet");
      }
      s->metrics.goal.angle_rad = *goal_deg * evaluator::kDegree;
      s->metrics.strict_goal.angle_rad = *goal_deg * evaluator::kDegree;
      s->planner.best_of_n.goal = s->metrics.goal;
      if (given->selection) sweep.selections = {evaluator::parseSelection(*selection)};
      if (!ns->empty()) sweep.candidates = parseInts("--n", *ns);
      if (!flow_steps->empty()) sweep.flow_steps = parseInts("--flow-steps", *flow_steps);
      if (!denoise_steps->empty())
        sweep.denoise_steps = parseInts("--denoise-steps", *denoise_steps);
      if (!noise_scales->empty())
        sweep.noise_scales = parseNonNegativeDoubles("--noise-scale", *noise_scales);
      if (given->goal_completion) {
        if (*goal_completion != "off") sweep.goal_completion.push_back(true);
        if (*goal_completion != "on") sweep.goal_completion.push_back(false);
      }
      std::vector<evaluator::PlannerSpec> labelled;
      for (const std::string& text : *planners)
        labelled.push_back(evaluator::parsePlannerSpec(text));
      s->planners = evaluator::expandSweep(labelled, sweep);
      s->planner.model_path = resolveModel(s->planner.model_path);
      for (const auto& p : s->planners) {
        if (p.isPolicy() && s->planner.model_path.empty())
          throw Error("--planner " + p.label() + " needs --model (a file from fmp train)");
      }
      s->note = "fmp eval";
      std::optional<int64_t> suite_id;
      {
        db::Database suite_db = db::Database::open(s->suite_path, db::OpenMode::ReadOnly);
        suite_id = evaluator::findSuite(suite_db, s->suite).id;
      }
      const RobotModel robot =
          robotFor(*urdf, s->suite_path, suite_id, linkMeshModeFromName(*link_meshes));
      ProgressClock clock;
      const evaluator::EvalReport r = evaluator::runEvaluation(
          *s, robot, evaluator::makeBuiltinPlanner, [&](const evaluator::EvalProgressInfo& p) {
            if (!clock.due(p.done, p.total)) return;
            spdlog::info("task {}/{} ({})  {:.2f}/s  success {:.1f}%  ETA {:.0f} s", p.done,
                         p.total, p.label, clock.rate(),
                         p.done > 0 ? 100.0 * p.successes / p.done : 0.0, clock.etaS());
          });
      std::cout << r.results_path << ": suite " << r.suite_hash << " (" << r.suite_tasks
                << " tasks), run " << r.run_id << ", " << r.seconds << " s\n";
      for (const evaluator::PlannerRunReport& pr : r.runs) {
        std::cout << "  " << pr.label << (pr.diversity ? " [diversity]" : "") << " (eval run "
                  << pr.eval_run_id << "): " << pr.processed << " of " << pr.pending
                  << " pending done";
        if (pr.pending == 0) std::cout << " (already complete)";
        if (pr.retried > 0) std::cout << " (" << pr.retried << " retried after an error)";
        for (const auto& [status, n] : pr.by_status) std::cout << ", " << status << " " << n;
        if (pr.processed > 0 && !pr.diversity)
          std::cout << ", screen_rejected " << pr.screen_rejected;
        std::cout << "\n";
      }
      return 0;
    };
  });
}

void addReportCommand(CLI::App& app, Action& action) {
  auto s = std::make_shared<evaluator::ReportSettings>();
  s->plot_script = (sourceDir() / "scripts" / "plot_results.py").string();
  s->python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  auto no_plots = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Write a Markdown report (Table I blocks, diversity, sweeps, plots) from a results db");
  cmd->add_option("--results", s->results_path, "Results database (fmp eval)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", s->out_dir, "Report folder")->capture_default_str();
  cmd->add_option("--plot-script", s->plot_script, "Plot script")->capture_default_str();
  cmd->add_option("--python", s->python, "Python with matplotlib (Debian's python3-matplotlib)")
      ->capture_default_str();
  cmd->add_flag("--no-plots", *no_plots, "Skip the PNG plots");
  cmd->add_option("--views", s->views,
                  "Viewer pages (fmp view) of the K most informative tasks, linked from the report")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([&action, s, no_plots] {
    action = [s, no_plots] {
      if (*no_plots) s->plot_script.clear();
      const evaluator::ReportResult r = evaluator::writeReport(*s);
      if (!r.plot_message.empty()) spdlog::warn("{}", r.plot_message);
      std::cout << "report: " << std::filesystem::absolute(r.markdown_path).string() << "\n";
      for (const std::string& p : r.plots) std::cout << "  plot: " << p << "\n";
      for (const std::string& v : r.views) std::cout << "  view: " << v << "\n";
      return 0;
    };
  });
}

}  // namespace

void addEvalCommands(CLI::App& app, Action& action) {
  addSuiteCommand(app, action);
  addEvalCommand(app, action);
  addReportCommand(app, action);
}

}  // namespace fmp::cli
