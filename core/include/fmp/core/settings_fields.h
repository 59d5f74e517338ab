// One field list per settings struct: its JSON form, loading with defaults, the settings hash
// and the resume check all walk the same list, so a new setting is added in one place.
//
// A settings struct lists its fields once, as a static member template:
//
//   template <class Self, class Visit>
//   static void fields(Self& s, Visit&& visit) {
//     visit("/steps", s.steps);
//     visit("/camera/width", s.camera.width);
//   }
//
// Each path is a JSON pointer; each value is anything nlohmann::json converts both ways (an
// Eigen::Isometry3d is written as its 4x4 matrix, row by row).
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"

namespace nlohmann {
template <>
struct adl_serializer<Eigen::Isometry3d> {
  static void to_json(json& j, const Eigen::Isometry3d& t) {
    j = json::array();
    for (int r = 0; r < 4; ++r) j.push_back({t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
  }
  static void from_json(const json& j, Eigen::Isometry3d& t) {
    if (!j.is_array() || j.size() != 4)
      throw json::other_error::create(501, "not a 4x4 matrix", &j);
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      if (!j[r].is_array() || j[r].size() != 4)
        throw json::other_error::create(501, "not a 4x4 matrix", &j);
      for (int c = 0; c < 4; ++c) m(r, c) = j[r][c].get<double>();
    }
    t.matrix() = m;
  }
};
}  // namespace nlohmann

namespace fmp::settings {

/// Every listed field of `s`, at its path.
template <class S>
nlohmann::json toJson(const S& s) {
  nlohmann::json j = nlohmann::json::object();
  S::fields(s, [&](const char* path, const auto& value) {
    j[nlohmann::json::json_pointer(path)] = value;
  });
  return j;
}

/// Sets each listed field that `j` holds; a field it lacks keeps its value in `s` (a file
/// written before the field existed loads with the default). A value of the wrong type throws
/// fmp::Error "<where>: <path>: expected <type>, got <value>".
template <class S>
void readJson(const nlohmann::json& j, S& s, const std::string& where) {
  if (!j.is_object())
    throw Error(where + ": expected a JSON object, got " + std::string(j.type_name()));
  S::fields(s, [&](const char* path, auto& value) {
    const nlohmann::json::json_pointer pointer(path);
    if (!j.contains(pointer)) return;
    try {
      value = j.at(pointer).get<std::decay_t<decltype(value)>>();
    } catch (const nlohmann::json::exception&) {
      throw Error(where + ": " + std::string(path) + ": expected " +
                  nlohmann::json(value).type_name() + ", got " + j.at(pointer).dump());
    }
  });
}

/// `S{}` with the fields `j` holds.
template <class S>
S fromJson(const nlohmann::json& j, const std::string& where) {
  S s{};
  readJson(j, s, where);
  return s;
}

/// `fnv1a64:` hash of every listed field (absent ones at their defaults).
template <class S>
std::string hash(const S& s) {
  return contentHash(toJson(s).dump());
}

/// The first listed field whose value in `stored` (a field it lacks counting as its default)
/// differs from its value in `now`, as "<path> = <stored>; this run asks for <now>"; nothing when
/// every field agrees. This is the resume rule: a field added since `stored` was written matches
/// as long as this run keeps its default.
template <class S>
std::optional<std::string> firstDifference(const nlohmann::json& stored, const S& now) {
  const nlohmann::json defaults = toJson(S{});
  const nlohmann::json current = toJson(now);
  std::optional<std::string> found;
  S::fields(now, [&](const char* path, const auto&) {
    if (found) return;
    const nlohmann::json::json_pointer pointer(path);
    const nlohmann::json& was =
        stored.is_object() && stored.contains(pointer) ? stored.at(pointer) : defaults.at(pointer);
    if (was != current.at(pointer))
      found = std::string(path) + " = " + was.dump() + "; this run asks for " +
              current.at(pointer).dump();
  });
  return found;
}

}  // namespace fmp::settings
