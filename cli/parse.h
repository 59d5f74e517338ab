// Parsing of number-list flags ("x,y,z", "[q1, q2, ...]") shared by the fmp subcommands.
#pragma once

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

}  // namespace fmp::cli
