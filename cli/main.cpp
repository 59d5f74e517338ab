// Entry point of the `fmp` command line: global flags, subcommand dispatch, one-line errors.
#include <iostream>
#include <set>
#include <streambuf>
#include <string>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/core/log.h"
#include "fmp/core/shutdown.h"
#include "fmp/core/version.h"

namespace {

/// Discards what is written to it (std::cout under -q).
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return traits_type::not_eof(c); }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

/// The chosen command path, e.g. "db query".
std::string commandPath(const CLI::App& app) {
  std::string path;
  const CLI::App* at = &app;
  while (true) {
    const std::vector<const CLI::App*> chosen =
        at->get_subcommands([](const CLI::App*) { return true; });
    const CLI::App* next = nullptr;
    for (const CLI::App* c : chosen) {
      if (c->parsed()) next = c;
    }
    if (!next) break;
    path += (path.empty() ? "" : " ") + next->get_name();
    at = next;
  }
  return path;
}

/// Commands whose stdout is their result, not a progress summary.
bool inspects(const CLI::App& app) {
  static const std::set<std::string> inspection = {
      "db info",  "db query",    "db check",   "db stats",      "db runs",    "robot info",
      "robot fk", "robot check", "model info", "spec validate", "spec prompt"};
  return inspection.count(commandPath(app)) > 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "fmp — learned manipulator motion planning: scene generation, expert "
      "trajectories, Flow Motion Policy training and evaluation, all in SQLite."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("fmp ") + fmp::codeVersion());
  bool verbose = false, quiet = false;
  app.add_flag("-v,--verbose", verbose, "More log output (debug level)");
  app.add_flag("-q,--quiet", quiet,
               "Print nothing but errors (inspection commands — db info/query/check/stats/runs, "
               "robot, model info, spec — still print what they were asked for)");
  fmp::cli::Action action;
  fmp::cli::addRobotCommands(app, action);
  fmp::cli::addDbCommands(app, action);
  fmp::cli::addSpecCommands(app, action);
  fmp::cli::addGenerateCommands(app, action);
  fmp::cli::addExpertCommands(app, action);
  fmp::cli::addSceneCommands(app, action);
  fmp::cli::addPolicyCommands(app, action);
  fmp::cli::addEvalCommands(app, action);
  fmp::cli::addViewCommands(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  fmp::setVerbosity(quiet ? -2 : (verbose ? 1 : 0));
  // -q on a job (generate, expert, train, eval, report, suite make, db merge, import, ...): its
  // summary on stdout goes too. An inspection command's stdout is what was asked for; it stays.
  NullBuffer null;
  std::streambuf* const cout_buffer = std::cout.rdbuf();
  if (quiet && !inspects(app)) std::cout.rdbuf(&null);
  struct Restore {
    std::streambuf* buffer;
    ~Restore() { std::cout.rdbuf(buffer); }
  } restore{cout_buffer};
  // SIGINT / SIGTERM (Ctrl-C, Slurm's preemption and scancel): generate, expert, eval and train
  // stop between items, mark their run interrupted, and fmp exits with 128 + the signal.
  fmp::installShutdownHandlers();
  try {
    return action ? action() : 0;
  } catch (const fmp::Interrupted& e) {
    std::cerr << "fmp: " << e.what() << "\n";
    return 128 + e.signal();
  } catch (const fmp::Error& e) {
    std::cerr << "fmp: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "fmp: internal error: " << e.what() << "\n";
    return 2;
  }
}
