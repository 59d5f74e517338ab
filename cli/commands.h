// Registration of the `fmp` subcommands; each returns through exceptions, never exit().
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace fmp::cli {

/// The action a parsed subcommand runs; returns the process exit code.
using Action = std::function<int()>;

/// Adds --workers, --isolation and --hard-deadline to a batch command (`item`: "problem" or
/// "task", `budget_flag`: the per-item budget the default deadline derives from).
void addWorkerOptions(CLI::App& cmd, int& workers, std::string& isolation, double& hard_deadline_s,
                      const std::string& item, const std::string& budget_flag,
                      const std::string& zero_means = "");

/// `robots/NAME/NAME.urdf` of the source tree for a robot fmp ships; throws fmp::Error listing
/// the shipped robots otherwise.
std::string shippedRobotUrdf(const std::string& name);
/// Adds `--robot NAME` (a shipped robot, `shippedRobotUrdf`) beside the command's `--urdf`
/// option, which it sets and excludes.
void addRobotNameOption(CLI::App& cmd, CLI::Option* urdf_option, std::string& urdf);

/// Adds `fmp robot ...`; sets `action` when one of its subcommands is chosen.
void addRobotCommands(CLI::App& app, Action& action);
/// Adds `fmp db ...`.
void addDbCommands(CLI::App& app, Action& action);
/// Adds `fmp spec validate|prompt`.
void addSpecCommands(CLI::App& app, Action& action);
/// Adds `fmp scene export`, `fmp export moveit|ompl-benchmark` and `fmp import mesh|moveit`.
void addSceneCommands(CLI::App& app, Action& action);
/// Adds `fmp generate`.
void addGenerateCommands(CLI::App& app, Action& action);
/// Adds `fmp expert`.
void addExpertCommands(CLI::App& app, Action& action);
/// Adds `fmp train` and `fmp plan`.
void addPolicyCommands(CLI::App& app, Action& action);
/// Adds `fmp suite make`, `fmp eval` and `fmp report`.
void addEvalCommands(CLI::App& app, Action& action);
/// Adds `fmp view`.
void addViewCommands(CLI::App& app, Action& action);

}  // namespace fmp::cli
