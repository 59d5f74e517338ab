// `fmp suite make`, `fmp eval` and `fmp report`: held-out evaluation.
#include "commands.h"

namespace fmp::cli {

void addEvalCommands(CLI::App& /*app*/, Action& /*action*/) {}

}  // namespace fmp::cli
