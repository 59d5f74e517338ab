// Model files by path or shipped name (see fmp/policy/model_path.h).
#include "fmp/policy/model_path.h"

#include <filesystem>

#include "fmp/core/error.h"

namespace fmp::policy {

std::string resolveModelPath(const std::string& given, const std::string& models_dir,
                             const std::string& what) {
  if (given.empty() || std::filesystem::exists(given)) return given;
  const std::filesystem::path shipped = std::filesystem::path(models_dir) / (given + ".pt");
  if (given.find('/') == std::string::npos && std::filesystem::exists(shipped))
    return shipped.string();
  throw Error(what + " " + given + ": no such file, and no shipped model " + shipped.string() +
              " (shipped models are the .pt files of " + models_dir + ")");
}

}  // namespace fmp::policy
