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
// Eigen::Isometry3d is written as its 4x4 matrix, row by row), or a value with its own
// conversion (settings::named for an enum written by name, settings::coded for any other).
// A third argument makes a field conditional: it is written only when the condition holds
// (`visit("/denoise_steps", s.denoise_steps, s.family == "dmp")`) and read whenever the JSON
// holds it; a condition may look at fields listed before it, which are read first.
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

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

/// A field stored in its own form: `write(value)` gives its JSON, `read(json, value)` sets it
/// back (and may throw fmp::Error, which readJson prefixes with where and the path).
template <class T, class Write, class Read>
struct Coded {
  T& value;
  Write write;
  Read read;
};

template <class T, class Write, class Read>
Coded<T, Write, Read> coded(T& value, Write write, Read read) {
  return {value, std::move(write), std::move(read)};
}

/// An enum (or any value with names) stored as its name: `name(value)` and `parse(text)`.
template <class T, class Name, class Parse>
auto named(T& value, Name name, Parse parse) {
  return coded(
      value,
      [name](const std::remove_const_t<T>& v) { return nlohmann::json(std::string(name(v))); },
      [parse](const nlohmann::json& j, std::remove_const_t<T>& v) {
        if (!j.is_string()) throw Error("expected a name, got " + j.dump());
        v = parse(j.get<std::string>());
      });
}

namespace internal {

template <class T>
nlohmann::json written(const T& value) {
  return value;
}
template <class T, class Write, class Read>
nlohmann::json written(const Coded<T, Write, Read>& field) {
  return field.write(field.value);
}

template <class T>
void read(const nlohmann::json& j, T& value) {
  value = j.get<T>();
}
template <class T, class Write, class Read>
void read(const nlohmann::json& j, Coded<T, Write, Read>&& field) {
  field.read(j, field.value);
}

}  // namespace internal

/// Every listed field of `s` (a conditional one where its condition holds), at its path.
template <class S>
nlohmann::json toJson(const S& s) {
  nlohmann::json j = nlohmann::json::object();
  S::fields(s, [&](const char* path, auto&& value, bool written = true) {
    if (written) j[nlohmann::json::json_pointer(path)] = internal::written(value);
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
  S::fields(s, [&](const char* path, auto&& value, bool = true) {
    const nlohmann::json::json_pointer pointer(path);
    if (!j.contains(pointer)) return;
    try {
      internal::read(j.at(pointer), std::forward<decltype(value)>(value));
    } catch (const nlohmann::json::exception&) {
      throw Error(where + ": " + std::string(path) + ": expected " +
                  internal::written(value).type_name() + ", got " + j.at(pointer).dump());
    } catch (const Error& e) {
      throw Error(where + ": " + std::string(path) + ": " + e.what());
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
  S::fields(now, [&](const char* path, auto&&, bool written = true) {
    if (found || !written) return;
    const nlohmann::json::json_pointer pointer(path);
    const nlohmann::json& was = stored.is_object() && stored.contains(pointer)
                                    ? stored.at(pointer)
                                    : defaults.value(pointer, current.at(pointer));
    if (was != current.at(pointer))
      found = std::string(path) + " = " + was.dump() + "; this run asks for " +
              current.at(pointer).dump();
  });
  return found;
}

}  // namespace fmp::settings
