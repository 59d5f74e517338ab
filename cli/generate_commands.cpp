// `fmp generate`: one resumable, deterministic shard of scenes and problems from a spec.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/core/settings_fields.h"
#include "fmp/generator/generate.h"
#include "parse.h"

namespace fmp::cli {
namespace {

Eigen::Vector3d parseVector(const std::string& text, const std::string& flag) {
  const std::vector<double> v = parseNumbers(flag, text, 3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

generator::GenerateSettings readSettingsFile(const std::string& path) {
  return settings::fromJson<generator::GenerateSettings>(readJsonFile(path, "generation settings"),
                                                         path);
}

}  // namespace

void addGenerateCommands(CLI::App& app, Action& action) {
  auto s = std::make_shared<generator::GenerateSettings>();
  auto urdf = std::make_shared<std::string>(FMP_DEFAULT_URDF);
  auto eye = std::make_shared<std::string>("1.2,0.0,1.0");
  auto look = std::make_shared<std::string>("0.5,0.0,0.0");
  CLI::App* cmd = app.add_subcommand(
      "generate", "Generate scenes, point clouds and start/goal problems from a spec into a shard");
  cmd->add_option("--spec", s->spec_path, "Scene family spec (JSON, see scenes/README.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", s->out,
                  "Shard database to fill (created if missing; resumes if present)")
      ->required();
  cmd->add_option("--scenes", s->scenes, "Scenes to generate")->capture_default_str();
  cmd->add_option("--problems-per-scene", s->problems_per_scene, "Start/goal problems per scene")
      ->capture_default_str();
  cmd->add_option("--seed", s->seed, "Job seed; scene i uses a seed derived from (seed, family, i)")
      ->capture_default_str();
  cmd->add_option("--split", s->split, "train | val | heldout (held-out specs only make heldout)")
      ->capture_default_str();
  cmd->add_option("--points", s->scene.points, "Scene point-cloud size")->capture_default_str();
  cmd->add_option("--cloud", s->scene.cloud,
                  "surface (area-weighted) | camera (one ray-cast depth view)")
      ->capture_default_str();
  cmd->add_option("--camera-eye", *eye, "Depth camera position x,y,z (m, base frame)")
      ->capture_default_str();
  cmd->add_option("--camera-target", *look, "Point the depth camera looks at x,y,z")
      ->capture_default_str();
  addRobotNameOption(*cmd, cmd->add_option("--urdf", *urdf, "Robot URDF (default: fmp's UR5e)"),
                     *urdf);
  cmd->add_option("--placement-tries", s->scene.placement_tries,
                  "Rejection-sampling tries per object")
      ->capture_default_str();
  auto settings_file = std::make_shared<std::string>();
  cmd->add_option("--settings", *settings_file,
                  "Generation settings JSON (as a run stores them in runs.settings_json; keys "
                  "it lacks keep their defaults); the flags given beside it override it")
      ->check(CLI::ExistingFile);
  cmd->callback([&action, s, urdf, eye, look, settings_file, cmd] {
    // A flag given on the command line wins over the settings file: its field (the flag's
    // name, dashes as underscores) is taken from the parsed flags.
    std::vector<std::string> given;
    for (const CLI::Option* o : cmd->get_options())
      if (o->count() > 0 && o->get_name().rfind("--", 0) == 0) {
        std::string field = o->get_name().substr(2);
        std::replace(field.begin(), field.end(), '-', '_');
        given.push_back("/" + field);
      }
    const bool camera_given = cmd->count("--camera-eye") > 0 || cmd->count("--camera-target") > 0;
    action = [s, urdf, eye, look, settings_file, given, camera_given] {
      if (!settings_file->empty()) {
        const nlohmann::json flags = settings::toJson(*s);
        nlohmann::json merged = settings::toJson(readSettingsFile(*settings_file));
        for (const std::string& path : given) {
          const nlohmann::json::json_pointer pointer(path);
          if (flags.contains(pointer)) merged[pointer] = flags.at(pointer);
        }
        settings::readJson(merged, *s, *settings_file);
      }
      if (settings_file->empty() || camera_given)
        s->scene.camera.base_T_camera = generator::lookAt(parseVector(*eye, "--camera-eye"),
                                                          parseVector(*look, "--camera-target"));
      const RobotModel robot = RobotModel::fromUrdfFile(*urdf);
      ProgressClock clock;
      const generator::GenerateReport r =
          generator::generateShard(*s, robot, [&](int done, int total, int problems) {
            if (!clock.due(done, total)) return;
            spdlog::info("scene {}/{}  {:.2f} scenes/s  {} problems  ETA {:.0f} s", done, total,
                         clock.rate(), problems, clock.etaS());
          });
      std::cout << s->out << ": " << r.scenes_written << " scenes and " << r.problems_written
                << " problems written";
      if (r.scenes_skipped > 0)
        std::cout << ", " << r.scenes_skipped << " scenes already present (resumed)";
      if (r.scenes_barren > 0)
        std::cout << ", " << r.scenes_barren << " scenes skipped without a valid problem";
      std::cout << " in " << r.seconds << " s (run " << r.run_id << ")\n";
      if (!r.rejections.empty()) {
        std::cout << "rejections:\n";
        for (const auto& [reason, n] : r.rejections)
          std::cout << "  " << reason << ": " << n << "\n";
      }
      return 0;
    };
  });
}

}  // namespace fmp::cli
