// Where a model given on a command line or to fmp.Policy lives (Torch-free).
#pragma once

#include <string>

namespace fmp::policy {

/// A policy given as a model file, or by the name of a model shipped in `models_dir`
/// (`ur5e-fmp` -> models_dir/ur5e-fmp.pt; a name has no '/'). "" stays "". Throws fmp::Error
/// naming `what`, the value and the shipped models' folder otherwise.
std::string resolveModelPath(const std::string& given, const std::string& models_dir,
                             const std::string& what = "--model");

}  // namespace fmp::policy
