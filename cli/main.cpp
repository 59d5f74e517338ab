// Entry point of the `fmp` command line: global flags, subcommand dispatch, one-line errors.
#include <iostream>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/core/log.h"
#include "fmp/core/version.h"

int main(int argc, char** argv) {
  CLI::App app{"fmp — learned manipulator motion planning: scene generation, expert "
               "trajectories, Flow Motion Policy training and evaluation, all in SQLite."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("fmp ") + fmp::codeVersion());
  bool verbose = false, quiet = false;
  app.add_flag("-v,--verbose", verbose, "More log output (debug level)");
  app.add_flag("-q,--quiet", quiet, "Only warnings and errors");
  fmp::cli::Action action;
  fmp::cli::addRobotCommands(app, action);
  fmp::cli::addDbCommands(app, action);
  fmp::cli::addSpecCommands(app, action);
  fmp::cli::addGenerateCommands(app, action);
  fmp::cli::addExpertCommands(app, action);
  fmp::cli::addSceneCommands(app, action);
  fmp::cli::addPolicyCommands(app, action);
  fmp::cli::addEvalCommands(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  fmp::setVerbosity(quiet ? -1 : (verbose ? 1 : 0));
  try {
    return action ? action() : 0;
  } catch (const fmp::Error& e) {
    std::cerr << "fmp: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "fmp: internal error: " << e.what() << "\n";
    return 2;
  }
}
