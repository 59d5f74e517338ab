// Parsing of number-list flags ("x,y,z", "[q1, q2, ...]") shared by the fmp subcommands.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "fmp/core/error.h"
#include "fmp/policy/model_path.h"

namespace fmp::cli {

/// A JSON file given to a flag; "<path>: cannot read <what>" or "<path>: not valid JSON: ..."
/// otherwise.
inline nlohmann::json readJsonFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read " + what);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
}

/// Numbers separated by commas, spaces or brackets. `expected` > 0 demands that many; the
/// message names `option`, the text and the offending token.
inline std::vector<double> parseNumbers(const std::string& option, const std::string& text,
                                        size_t expected = 0) {
  std::string s = text;
  for (char& c : s) {
    if (c == ',' || c == '[' || c == ']') c = ' ';
  }
  std::istringstream in(s);
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    try {
      size_t used = 0;
      values.push_back(std::stod(token, &used));
      if (used != token.size()) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      throw Error(option + " " + text + ": '" + token + "' is not a number");
    }
  }
  if (expected > 0 && values.size() != expected) {
    throw Error(option + " " + text + ": expected " + std::to_string(expected) +
                " comma-separated numbers, got " + std::to_string(values.size()));
  }
  return values;
}

/// The source tree, found from the default URDF (<source>/robots/ur5e/ur5e.urdf).
inline std::filesystem::path sourceDir() {
  return std::filesystem::path(FMP_DEFAULT_URDF).parent_path().parent_path().parent_path();
}

/// "a,b,c" -> {"a", "b", "c"} (empty items dropped).
inline std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (char c : text + ",") {
    if (c == ',') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else if (c != ' ') {
      item += c;
    }
  }
  return out;
}

/// Paces a long job's progress lines: `due(done, total)` is true at most every 2 s and at the
/// end; `rate()` (items/s) and `etaS()` then describe the work so far.
class ProgressClock {
 public:
  bool due(int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_ < std::chrono::seconds(2)) return false;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    rate_ = elapsed > 0 ? done / elapsed : 0.0;
    eta_s_ = rate_ > 0 ? (total - done) / rate_ : 0.0;
    return true;
  }
  double rate() const { return rate_; }
  double etaS() const { return eta_s_; }

 private:
  std::chrono::steady_clock::time_point start_{std::chrono::steady_clock::now()}, last_{start_};
  double rate_{0.0}, eta_s_{0.0};
};

/// A policy given as a model file, or by the name of a model shipped in the repository's
/// models/ folder (`ur5e-fmp` -> models/ur5e-fmp.pt). "" stays "".
inline std::string resolveModel(const std::string& given) {
  return policy::resolveModelPath(given, (sourceDir() / "models").string());
}

}  // namespace fmp::cli
