// `fmp expert`: fill a shard's problems with verified expert trajectories (resumable).
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/expert/batch.h"
#include "parse.h"
#include "stored_robot.h"

namespace fmp::cli {

void addWorkerOptions(CLI::App& cmd, int& workers, std::string& isolation, double& hard_deadline_s,
                      const std::string& item, const std::string& budget_flag,
                      const std::string& zero_means) {
  cmd.add_option("--workers", workers,
                 "Workers, each with its own collision worlds, planners and Ipopt")
      ->capture_default_str();
  cmd.add_option("--isolation", isolation,
                 "processes: one process per worker (own MUMPS, so Ipopt solves run in parallel; a "
                 "crash or hang "
                 "costs one " +
                     item + " an error row); threads: one process, Ipopt solves take turns")
      ->check(CLI::IsMember({"processes", "threads"}))
      ->capture_default_str();
  cmd.add_option("--hard-deadline", hard_deadline_s,
                 "Kill a worker process with no answer this many seconds after it took a " + item +
                     " (0 = " + (zero_means.empty() ? "2 x " + budget_flag + " + 10" : zero_means) +
                     ")")
      ->capture_default_str();
}

void addExpertCommands(CLI::App& app, Action& action) {
  auto s = std::make_shared<expert::BatchSettings>();
  auto urdf = std::make_shared<std::string>();
  auto settings_file = std::make_shared<std::string>();
  auto checker = std::make_shared<std::string>("spheres");
  CLI::App* cmd = app.add_subcommand(
      "expert",
      "Solve a shard's problems: OMPL seed -> Ipopt optimisation -> dense Bullet verification");
  cmd->add_option("--db", s->db_path, "Shard database (from fmp generate)")
      ->required()
      ->check(CLI::ExistingFile);
  auto isolation = std::make_shared<std::string>("processes");
  addWorkerOptions(*cmd, s->workers, *isolation, s->hard_deadline_s, "problem", "--timeout");
  cmd->add_option("--planner", s->expert.planner.planner,
                  "OMPL seed planner: rrtc, bitstar, rrtstar, prm, kpiece, ...")
      ->capture_default_str();
  cmd->add_option("--timeout", s->expert.problem_timeout_s, "Time budget per problem (s)")
      ->capture_default_str();
  cmd->add_option("--plan-time", s->expert.planner.time_limit_s, "OMPL time limit per attempt (s)")
      ->capture_default_str();
  cmd->add_option("--limit", s->limit, "Solve at most N pending problems (0 = all)")
      ->capture_default_str();
  cmd->add_option("--seed", s->expert.run_seed,
                  "Run seed; problem seeds derive from (seed, problem id)")
      ->capture_default_str();
  cmd->add_option("--waypoints", s->expert.optimizer.waypoints,
                  "At most K waypoints per trajectory (K follows the seed's length)")
      ->capture_default_str();
  cmd->add_option("--max-step", s->expert.optimizer.max_step_rad,
                  "Per-joint bound on one step (rad)")
      ->capture_default_str();
  cmd->add_option("--safety", s->expert.optimizer.safety_distance_m, "Minimum clearance d_safe (m)")
      ->capture_default_str();
  cmd->add_option("--checker", *checker,
                  "Hot-loop collision checker: spheres (fast, conservative sphere model) or "
                  "bullet; the stored "
                  "trajectory is verified by Bullet either way")
      ->check(CLI::IsMember({"spheres", "bullet"}))
      ->capture_default_str();
  cmd->add_option(
      "--settings", *settings_file,
      "Expert settings JSON (as stored in runs.settings_json); flags override nothing in it");
  cmd->add_option(
      "--urdf", *urdf,
      "Robot URDF (default: the robot the shard's problems store; given, it must be that robot)");
  cmd->callback([&action, s, urdf, settings_file, checker, isolation, cmd] {
    const bool checker_given = cmd->count("--checker") > 0;
    action = [s, urdf, settings_file, checker, isolation, checker_given] {
      s->isolation = parseWorkerIsolation(*isolation);
      s->expert.checker = parseCheckerKind(*checker);
      if (!settings_file->empty()) {
        s->expert =
            expert::ExpertSettings::fromJson(readJsonFile(*settings_file, "expert settings"));
        if (checker_given) s->expert.checker = parseCheckerKind(*checker);
      }
      const RobotModel robot = robotFor(*urdf, s->db_path);
      ProgressClock clock;
      const expert::BatchReport r =
          expert::runExpertBatch(*s, robot, [&](int done, int total, int ok) {
            if (!clock.due(done, total)) return;
            spdlog::info("problem {}/{}  {:.2f}/s  success {:.1f}%  ETA {:.0f} s", done, total,
                         clock.rate(), done > 0 ? 100.0 * ok / done : 0.0, clock.etaS());
          });
      std::cout << s->db_path << ": " << r.processed << " of " << r.pending
                << " pending problems solved in " << r.seconds << " s (run " << r.run_id << ")\n";
      for (const auto& [status, n] : r.by_status) std::cout << "  " << status << ": " << n << "\n";
      for (const auto& [source, n] : r.by_source)
        std::cout << "    from " << source << ": " << n << "\n";
      if (r.processed > 0) {
        std::cout << "  time per problem: plan " << r.plan_s / r.processed << " s, shortcut "
                  << r.simplify_s / r.processed << " s, Ipopt " << r.optimize_s / r.processed
                  << " s, verify " << r.verify_s / r.processed << " s\n";
        std::cout << "  checker " << checkerKindName(s->expert.checker) << ", screen_rejected "
                  << r.screen_rejected << " (candidates the screen passed and Bullet rejected)\n";
      }
      return 0;
    };
  });
}

}  // namespace fmp::cli
