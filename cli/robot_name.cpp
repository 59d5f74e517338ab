// `--robot NAME`: a robot fmp ships, by name, wherever a command takes `--urdf`.
#include <algorithm>
#include <filesystem>

#include "commands.h"
#include "fmp/core/error.h"
#include "parse.h"

namespace fmp::cli {

std::string shippedRobotUrdf(const std::string& name) {
  const std::filesystem::path robots = sourceDir() / "robots";
  const std::filesystem::path urdf = robots / name / (name + ".urdf");
  if (name.find('/') == std::string::npos && !name.empty() &&
      std::filesystem::is_regular_file(urdf))
    return urdf.string();
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(robots, ec)) {
    const std::string n = entry.path().filename().string();
    if (std::filesystem::is_regular_file(entry.path() / (n + ".urdf"))) names.push_back(n);
  }
  std::sort(names.begin(), names.end());
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw Error("--robot " + name + ": not a robot fmp ships (" + robots.string() +
              "/<name>/<name>.urdf: " + (list.empty() ? "none" : list) +
              "); give any other robot with --urdf");
}

void addRobotNameOption(CLI::App& cmd, CLI::Option* urdf_option, std::string& urdf) {
  cmd.add_option_function<std::string>(
         "--robot",
         [&urdf](const std::string& name) {
           try {
             urdf = shippedRobotUrdf(name);
           } catch (const Error& e) {
             throw CLI::ValidationError(e.what());  // reported as a usage error, exit code 2
           }
         },
         "A robot fmp ships, by name (robots/NAME/NAME.urdf with its config: ur5e, panda)")
      ->excludes(urdf_option);
}

}  // namespace fmp::cli
