// Log level control for the fmp logger (stderr, so stdout stays machine-readable).
#include "fmp/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace fmp {

void setVerbosity(int level) {
  static const bool installed = [] {
    auto logger = spdlog::stderr_color_mt("fmp");
    logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    spdlog::set_default_logger(logger);
    return true;
  }();
  (void)installed;
  spdlog::level::level_enum l = spdlog::level::info;
  if (level == -1) l = spdlog::level::warn;
  if (level <= -2) l = spdlog::level::err;
  if (level == 1) l = spdlog::level::debug;
  if (level >= 2) l = spdlog::level::trace;
  spdlog::set_level(l);
}

}  // namespace fmp
