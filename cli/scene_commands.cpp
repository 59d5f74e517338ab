// Placeholder registration (filled in with its commands).
#include "commands.h"

namespace fmp::cli {

void addSceneCommands(CLI::App&, Action&) {}

}  // namespace fmp::cli
