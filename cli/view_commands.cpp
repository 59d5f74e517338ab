// `fmp view`: a static browser page of a scene, a problem, a trajectory or an eval task.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "fmp/evaluator/view.h"
#include "parse.h"

namespace fmp::cli {

void addViewCommands(CLI::App& app, Action& action) {
  auto o = std::make_shared<evaluator::ViewOptions>();
  auto no_points = std::make_shared<bool>(false);
  auto no_fan = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("view",
                                     "Write a browser page (index.html, opens from disk, no "
                                     "server) of a scene, problem, trajectory or eval task");
  cmd->add_option("--db", o->db_path,
                  "Database with the scenes and problems (a shard, suite or results file; with "
                  "--task, --results when given)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--scene", o->scene_id, "Show this scene");
  cmd->add_option(
      "--problem", o->problem_id,
      "Show this problem: start, goal and the trajectories stored for it (the first 8)");
  cmd->add_option("--trajectory", o->trajectory_id, "Show this stored trajectory");
  cmd->add_option(
         "--results", o->results_path,
         "Eval results (fmp eval; default: --db); with --task, its scenes and problems are shown")
      ->check(CLI::ExistingFile);
  cmd->add_option(
      "--task", o->task,
      "Show this eval task (its problem id): every planner's path and the best-of-N fan");
  cmd->add_option("--planner", o->planners,
                  "Only these eval runs' planners (repeatable; default: all)");
  cmd->add_option("--model", o->model,
                  "Model that re-draws the fan (a file or a shipped name; default: the one the "
                  "eval run recorded)");
  cmd->add_option("--urdf", o->urdf, "Robot URDF (default: the robot the database stores)");
  cmd->add_option("--frame-step", o->frame_step_rad,
                  "Largest joint step between animation frames (rad)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-points", *no_points, "Leave the scene point cloud out");
  cmd->add_flag("--no-fan", *no_fan, "Do not re-draw the best-of-N candidates");
  cmd->add_option("--out", o->out_dir, "Folder for index.html and its files (created)")->required();
  cmd->callback([&action, o, no_points, no_fan] {
    action = [o, no_points, no_fan] {
      o->points = !*no_points;
      o->fans = !*no_fan;
      if (!o->model.empty()) o->model = resolveModel(o->model);
      const evaluator::ViewSummary s = evaluator::writeView(*o);
      for (const std::string& n : s.notes) spdlog::warn("{}", n);
      std::cout << "view: " << std::filesystem::absolute(s.index_path).string() << " ("
                << s.bytes / 1024 << " KiB, " << s.motions << " paths";
      if (s.candidates > 0) {
        std::cout << ", " << s.candidates << " candidates of " << s.fan_planner;
        if (!s.chosen_matches.is_null())
          std::cout << (s.chosen_matches.get<bool>() ? ", chosen = stored path"
                                                     : ", chosen differs from the stored path");
      }
      std::cout << ")\n";
      return 0;
    };
  });
}

}  // namespace fmp::cli
