// SQL text helpers private to db/src.
#pragma once

#include <string>

namespace fmp::db::internal {

/// "name" with embedded quotes doubled: a safe SQL identifier for table and column names.
inline std::string quoteIdentifier(const std::string& name) {
  std::string out = "\"";
  for (char c : name) {
    out += c;
    if (c == '"') out += '"';
  }
  return out + "\"";
}

}  // namespace fmp::db::internal
