// Logging: one spdlog logger for the whole program, its level set by --verbose/--quiet.
#pragma once

#include <spdlog/spdlog.h>

namespace fmp {

/// -2 quiet (errors only: -q), -1 warnings and errors, 0 normal (info), 1 verbose (debug), 2 trace.
void setVerbosity(int level);

}  // namespace fmp
