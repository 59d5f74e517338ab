// Parsing of number-list flags ("x,y,z", "[q1, q2, ...]") shared by the fmp subcommands.
#pragma once

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "fmp/core/error.h"

namespace fmp::cli {

/// Numbers separated by commas, spaces or brackets. `expected` > 0 demands that many; the
/// message names `option`, the text and the offending token.
inline std::vector<double> parseNumbers(const std::string& option, const std::string& text, size_t expected = 0) {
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
    throw Error(option + " " + text + ": expected " + std::to_string(expected) + " comma-separated numbers, got " +
                std::to_string(values.size()));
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

/// A policy given as a model file, or by the name of a model shipped in the repository's
/// models/ folder (`ur5e-fmp` -> models/ur5e-fmp.pt). "" stays "".
inline std::string resolveModel(const std::string& given) {
  if (given.empty() || std::filesystem::exists(given)) return given;
  const std::filesystem::path shipped = sourceDir() / "models" / (given + ".pt");
  if (given.find('/') == std::string::npos && std::filesystem::exists(shipped)) return shipped.string();
  throw Error("--model " + given + ": no such file, and no shipped model " + shipped.string() +
              " (shipped models are the .pt files of " + (sourceDir() / "models").string() + ")");
}

}  // namespace fmp::cli
