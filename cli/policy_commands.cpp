// `fmp train` and `fmp plan`: the Flow Motion Policy from the command line.
#include "commands.h"

namespace fmp::cli {

void addPolicyCommands(CLI::App& /*app*/, Action& /*action*/) {}

}  // namespace fmp::cli
