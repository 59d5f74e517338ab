// Logging: one spdlog logger for the whole program, its level set by --verbose/--quiet.
#pragma once

#include <spdlog/spdlog.h>

namespace fmp {

/// -1 quiet (warnings and errors only), 0 normal (info), 1 verbose (debug), 2 trace.
void setVerbosity(int level);

}  // namespace fmp
