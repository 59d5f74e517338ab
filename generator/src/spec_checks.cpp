// The spec checks the schema cannot express (references, surfaces, levels, distributions), spec
// files read with duplicate keys found, and the entry points validateSpec / loadValidSpec.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <utility>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/generator/objects.h"
#include "fmp/generator/spec_validator.h"
#include "spec_text.h"

namespace fmp::generator {
using namespace spec_detail;

// ---------------------------------------------------------------------------------------------
// Semantic checks the schema cannot express.

namespace spec_detail {

/// Smallest and largest value a number or distribution can take; nullopt when malformed.
std::optional<std::pair<double, double>> valueRange(const json& v) {
  if (v.is_number()) return std::make_pair(v.get<double>(), v.get<double>());
  if (!v.is_object() || v.size() != 1) return std::nullopt;
  const std::string key = v.begin().key();
  const json& value = v.begin().value();
  if ((key == "uniform" || key == "int") && value.is_array() && value.size() == 2 &&
      value[0].is_number() && value[1].is_number()) {
    return std::make_pair(value[0].get<double>(), value[1].get<double>());
  }
  if (key == "normal" && value.is_object() && value.contains("min") && value.contains("max") &&
      value["min"].is_number() && value["max"].is_number()) {
    return std::make_pair(value["min"].get<double>(), value["max"].get<double>());
  }
  if (key == "choice" && value.is_array() && !value.empty() &&
      std::all_of(value.begin(), value.end(), [](const json& e) { return e.is_number(); })) {
    std::vector<double> values;
    for (const json& e : value) values.push_back(e.get<double>());
    return std::make_pair(*std::min_element(values.begin(), values.end()),
                          *std::max_element(values.begin(), values.end()));
  }
  return std::nullopt;
}

std::string numberText(double x) {
  if (std::isfinite(x) && std::floor(x) == x && std::fabs(x) < 1e15)
    return std::to_string(static_cast<long long>(x));
  return json(x).dump();
}

void checkDistributions(const json& v, const std::string& ptr, std::vector<SpecProblem>& out) {
  if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) checkDistributions(v[i], childPointer(ptr, i), out);
    return;
  }
  if (!v.is_object()) return;
  for (const char* key : {"uniform", "int"}) {
    if (!v.contains(key)) continue;
    const json& pair = v[key];
    if (pair.is_array() && pair.size() == 2 && pair[0].is_number() && pair[1].is_number() &&
        pair[0].get<double>() > pair[1].get<double>()) {
      out.push_back({childPointer(ptr, key), "expected lo <= hi, got " + shown(pair)});
    }
  }
  if (v.contains("normal") && v["normal"].is_object()) {
    const json& n = v["normal"];
    if (n.contains("min") && n.contains("max") && n["min"].is_number() && n["max"].is_number() &&
        n["min"].get<double>() > n["max"].get<double>()) {
      out.push_back(
          {childPointer(ptr, "normal"),
           "expected min <= max, got min " + shown(n["min"]) + " and max " + shown(n["max"])});
    }
  }
  for (const auto& [key, value] : v.items()) checkDistributions(value, childPointer(ptr, key), out);
}

struct ObjectInfo {
  std::string id;
  std::string kind;
  json params = json::object();
};

std::string surfaceList(const std::string& kind) {
  std::vector<std::string> names;
  for (const std::string& s : surfacesOfKind(kind)) {
    if (s == "level") {
      names.push_back("level");
      names.push_back("level:K");
    } else if (const KindInfo* info = findKind(kind); s == "top" && !info->top_needs.empty()) {
      names.push_back("top (only with " + info->top_needs + " 1)");
    } else {
      names.push_back(s);
    }
  }
  return joined(names, ", ");
}

/// Checks that `surface` exists on `object`; `defaulted` when the spec left it to the default.
void checkSurface(const ObjectInfo& object, const std::string& surface, bool defaulted,
                  const std::string& ptr, std::vector<SpecProblem>& out) {
  const KindInfo* info = findKind(object.kind);
  if (!info) return;  // the schema reports the kind
  std::string base = surface;
  std::optional<long> level;
  if (surface.rfind("level:", 0) == 0) {
    const std::string digits = surface.substr(6);
    if (digits.empty() || digits.size() > 6 ||
        digits.find_first_not_of("0123456789") != std::string::npos)
      return;
    base = "level";
    level = std::stol(digits);
  }
  if (base != "top" && base != "floor" && base != "level") return;  // the schema reports the name
  const std::vector<std::string>& offered = info->surfaces;
  const std::string name = singleQuoted(object.id) + " (" + object.kind + ")";
  if (std::find(offered.begin(), offered.end(), base) == offered.end()) {
    out.push_back(
        {ptr, name + " has no surface " + singleQuoted(surface) +
                  (defaulted ? " (the default)" : "") + "; a " + object.kind +
                  (offered.empty() ? " offers none" : " offers: " + surfaceList(object.kind))});
    return;
  }
  if (const std::string& flag = info->top_needs; !flag.empty() && base == "top") {
    const double off = info->params.at(flag);
    const auto on =
        object.params.contains(flag) ? valueRange(object.params[flag]) : std::make_pair(off, off);
    if (on && on->second < 1) {
      out.push_back({ptr, name + " has no surface 'top'" +
                              std::string(defaulted ? " (the default)" : "") + ": its " + flag +
                              " is 0 (set \"" + flag + "\": 1, or use 'floor')"});
    } else if (on && on->first < 1) {
      out.push_back({ptr, name + " may have no surface 'top': " + flag + " is " +
                              shown(object.params[flag]) + " (make it 1, or use 'floor')"});
    }
  }
  if (level && !info->level_param.empty()) {
    const std::string& key = info->level_param;
    const double fallback = info->params.at(key);  // NaN when required: the schema reports it
    const auto levels = object.params.contains(key) ? valueRange(object.params[key])
                                                    : std::make_pair(fallback, fallback);
    if (!levels) return;
    const double k = static_cast<double>(*level);
    if (k >= levels->second) {
      const long n = std::lround(levels->second);
      out.push_back({ptr, "level " + std::to_string(*level) + " does not exist: " + name + " has " +
                              (levels->first == levels->second ? "" : "at most ") +
                              std::to_string(n) + " " + key + " (levels 0 to " +
                              std::to_string(n - 1) + ")"});
    } else if (k >= levels->first) {
      out.push_back({ptr, "level " + std::to_string(*level) + " may not exist: " + name +
                              " has as few as " + numberText(levels->first) + " " + key + " (" +
                              key + " is " + shown(object.params[key]) + ")"});
    }
  }
}

std::string stringAt(const json& o, const char* key) {
  return o.is_object() && o.contains(key) && o[key].is_string() ? o[key].get<std::string>()
                                                                : std::string();
}

void checkReferences(const json& spec, std::vector<SpecProblem>& out) {
  if (!spec.is_object()) return;
  std::vector<ObjectInfo> objects;
  std::map<std::string, size_t> first;  // id -> index of its first definition
  const json empty_array = json::array();
  const json& object_list =
      spec.contains("objects") && spec["objects"].is_array() ? spec["objects"] : empty_array;
  for (size_t i = 0; i < object_list.size(); ++i) {
    const json& o = object_list[i];
    ObjectInfo info;
    info.id = stringAt(o, "id");
    info.kind = stringAt(o, "kind");
    if (o.is_object() && o.contains("params") && o["params"].is_object()) info.params = o["params"];
    if (!info.id.empty()) {
      const auto [it, inserted] = first.emplace(info.id, i);
      if (!inserted) {
        out.push_back({childPointer(childPointer("/objects", i), "id"),
                       "duplicate id " + singleQuoted(info.id) + " (first used by /objects/" +
                           std::to_string(it->second) + ")"});
      }
    }
    objects.push_back(std::move(info));
  }
  const auto idsBefore = [&](size_t end) {
    std::vector<std::string> ids;
    for (size_t j = 0; j < end && j < objects.size(); ++j) {
      const std::string& id = objects[j].id;
      if (!id.empty() && std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
    }
    return ids;
  };

  for (size_t i = 0; i < object_list.size(); ++i) {
    const json& o = object_list[i];
    if (!o.is_object() || !o.contains("place") || !o["place"].is_object()) continue;
    const json& place = o["place"];
    const std::string ptr = childPointer(childPointer("/objects", i), "place");
    const std::string relation = stringAt(place, "relation");
    if (relation == "within_reach") {
      const auto lo = place.contains("min_distance") ? valueRange(place["min_distance"])
                                                     : std::make_pair(0.3, 0.3);
      const auto hi = place.contains("max_distance") ? valueRange(place["max_distance"])
                                                     : std::make_pair(0.8, 0.8);
      if (lo && hi && lo->second > hi->first) {
        out.push_back({ptr + "/min_distance", "expected min_distance <= max_distance, got " +
                                                  numberText(lo->second) + " > " +
                                                  numberText(hi->first)});
      }
      continue;
    }
    const char* key = relation == "on"             ? "support"
                      : relation == "inside"       ? "container"
                      : relation == "against_wall" ? "wall"
                                                   : nullptr;
    if (!key) continue;
    const std::string other = stringAt(place, key);
    if (other.empty()) continue;
    const std::string ref_ptr = childPointer(ptr, key);
    const auto found = first.find(other);
    if (found == first.end()) {
      const std::vector<std::string> earlier = idsBefore(i);
      out.push_back({ref_ptr, "no object with id " + singleQuoted(other) +
                                  (earlier.empty() ? " (no objects are defined before this one)"
                                                   : " defined before this one (earlier objects: " +
                                                         joined(earlier, ", ") + ")")});
      continue;
    }
    const size_t j = found->second;
    if (j == i) {
      out.push_back({ref_ptr, "an object cannot be placed relative to itself"});
      continue;
    }
    if (j > i) {
      out.push_back({ref_ptr, "object " + singleQuoted(other) + " is defined later (/objects/" +
                                  std::to_string(j) +
                                  "); objects are placed in order, so move it before this one"});
      continue;
    }
    if (relation == "against_wall") {
      if (!objects[j].kind.empty() && objects[j].kind != "wall") {
        out.push_back({ref_ptr, singleQuoted(other) + " is a " + objects[j].kind +
                                    ", expected an object of kind wall"});
      }
      continue;
    }
    const bool defaulted = !place.contains("surface");
    const std::string surface =
        defaulted ? (relation == "on" ? "top" : "floor") : stringAt(place, "surface");
    if (!surface.empty())
      checkSurface(objects[j], surface, defaulted, defaulted ? ref_ptr : ptr + "/surface", out);
  }

  const json& targets =
      spec.contains("targets") && spec["targets"].is_array() ? spec["targets"] : empty_array;
  std::map<std::string, size_t> target_ids;
  bool all_zero = !targets.empty();
  for (size_t i = 0; i < targets.size(); ++i) {
    const json& t = targets[i];
    const std::string ptr = childPointer("/targets", i);
    const std::string id = stringAt(t, "id");
    if (!id.empty()) {
      const auto [it, inserted] = target_ids.emplace(id, i);
      if (!inserted) {
        out.push_back({ptr + "/id", "duplicate target id " + singleQuoted(id) +
                                        " (first used by /targets/" + std::to_string(it->second) +
                                        ")"});
      }
    }
    const bool zero = t.is_object() && t.contains("weight") && t["weight"].is_number() &&
                      t["weight"].get<double>() == 0;
    all_zero = all_zero && zero;
    const std::string object = stringAt(t, "object");
    if (object.empty()) continue;
    const auto found = first.find(object);
    if (found == first.end()) {
      const std::vector<std::string> ids = idsBefore(objects.size());
      out.push_back({ptr + "/object", "no object with id " + singleQuoted(object) + " (objects: " +
                                          (ids.empty() ? "none" : joined(ids, ", ")) + ")"});
      continue;
    }
    const bool defaulted = !t.contains("surface");
    const std::string surface = defaulted ? "top" : stringAt(t, "surface");
    if (!surface.empty()) {
      checkSurface(objects[found->second], surface, defaulted,
                   defaulted ? ptr + "/object" : ptr + "/surface", out);
    }
  }
  if (all_zero)
    out.push_back({"/targets", "all target weights are 0; at least one must be positive"});

  if (spec.contains("problems") && spec["problems"].is_object() &&
      spec["problems"].contains("start")) {
    const json& start = spec["problems"]["start"];
    if (start.is_object()) {
      const auto weight = [&](const char* k) {
        return start.contains(k) && start[k].is_number() ? start[k].get<double>() : 0.0;
      };
      if (weight("neutral") + weight("target") <= 0) {
        out.push_back(
            {"/problems/start", "the start weights are all 0; at least one must be positive"});
      }
    }
  }
}

/// Parses text, recording duplicate keys (which nlohmann::json would silently collapse).
struct ParsedText {
  json doc;
  std::vector<SpecProblem> problems;
  bool parsed{false};
};

ParsedText parseTracked(const std::string& text) {
  struct Frame {
    bool array{false};
    size_t next{0};
    std::string key;
    std::set<std::string> keys;
  };
  ParsedText result;
  std::vector<Frame> frames;
  std::vector<std::string> path;  // segments of the containers below the root
  const auto segment = [&]() -> std::string {
    if (frames.empty()) return "";
    Frame& f = frames.back();
    return f.array ? std::to_string(f.next++) : f.key;
  };
  const json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start: {
        const std::string seg = segment();
        if (!frames.empty()) path.push_back(seg);
        frames.push_back(Frame{event == json::parse_event_t::array_start, 0, "", {}});
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames.pop_back();
        if (!frames.empty()) path.pop_back();
        break;
      case json::parse_event_t::key: {
        Frame& f = frames.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) {
          std::string ptr;
          for (const std::string& s : path) ptr = childPointer(ptr, s);
          result.problems.push_back(
              {childPointer(ptr, f.key), "duplicate key (only the last value would be kept)"});
        }
        break;
      }
      case json::parse_event_t::value:
        if (!frames.empty() && frames.back().array) ++frames.back().next;
        break;
    }
    return true;
  };
  try {
    result.doc = json::parse(text, callback);
    result.parsed = true;
  } catch (const json::parse_error& e) {
    static const std::regex where(R"(at line (\d+), column (\d+): (.*))");
    const std::string what = e.what();
    std::smatch m;
    if (std::regex_search(what, m, where)) {
      result.problems.push_back({"", "invalid JSON at line " + m[1].str() + ", column " +
                                         m[2].str() + ": " + m[3].str()});
    } else {
      result.problems.push_back(
          {"", "invalid JSON at byte " + std::to_string(e.byte) + ": " + what});
    }
  }
  return result;
}

std::vector<SpecProblem> readSpec(const std::string& path, json& doc) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {{"", "cannot open the file"}};
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ParsedText parsed = parseTracked(text);
  if (!parsed.parsed) return parsed.problems;
  std::vector<SpecProblem> problems = validateSpec(parsed.doc);
  problems.insert(problems.end(), parsed.problems.begin(), parsed.problems.end());
  sortProblems(problems);
  doc = std::move(parsed.doc);
  return problems;
}

}  // namespace spec_detail

std::vector<std::string> surfacesOfKind(const std::string& kind) {
  const KindInfo* info = findKind(kind);
  return info ? info->surfaces : std::vector<std::string>{};
}

std::vector<SpecProblem> validateSpec(const nlohmann::json& spec) {
  std::vector<SpecProblem> problems = SchemaValidator::specSchema().validate(spec);
  checkDistributions(spec, "", problems);
  checkReferences(spec, problems);
  sortProblems(problems);
  return problems;
}

std::vector<SpecProblem> validateSpecFile(const std::string& path) {
  json doc;
  return readSpec(path, doc);
}

std::string formatProblem(const std::string& path, const SpecProblem& problem) {
  return path + ": " + (problem.pointer.empty() ? "/" : problem.pointer) + ": " + problem.message;
}

nlohmann::json loadValidSpec(const std::string& path) {
  json doc;
  const std::vector<SpecProblem> problems = readSpec(path, doc);
  if (!problems.empty()) {
    std::string message;
    for (const SpecProblem& p : problems)
      message += (message.empty() ? "" : "\n") + formatProblem(path, p);
    throw Error(message);
  }
  return doc;
}

}  // namespace fmp::generator
