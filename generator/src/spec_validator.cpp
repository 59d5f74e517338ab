// The spec JSON Schema validator, the semantic spec checks, the reach estimate and the LLM prompt.
#include "fmp/generator/spec_validator.h"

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

#ifndef FMP_SCENES_DIR
#define FMP_SCENES_DIR "scenes"
#endif

namespace fmp::embedded {
const char* specSchemaText();
}  // namespace fmp::embedded

namespace fmp::generator {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Small helpers: pointers, value display, type names, suggestions.

std::string escapeToken(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string childPointer(const std::string& ptr, const std::string& key) {
  return ptr + "/" + escapeToken(key);
}
std::string childPointer(const std::string& ptr, size_t index) {
  return ptr + "/" + std::to_string(index);
}

/// A value as JSON text, shortened so a message stays on one readable line.
std::string shown(const json& value) {
  std::string s = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

std::string singleQuoted(const std::string& s) { return "'" + s + "'"; }

bool isIntegral(const json& v) {
  if (v.is_number_integer()) return true;
  if (!v.is_number_float()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && std::floor(d) == d;
}

bool typeMatches(const std::string& type, const json& v) {
  if (type == "number") return v.is_number();
  if (type == "integer") return isIntegral(v);
  if (type == "string") return v.is_string();
  if (type == "object") return v.is_object();
  if (type == "array") return v.is_array();
  if (type == "boolean") return v.is_boolean();
  if (type == "null") return v.is_null();
  return false;
}

std::string typeNoun(const std::string& type) {
  if (type == "integer") return "an integer";
  if (type == "object") return "an object";
  if (type == "array") return "an array";
  if (type == "null") return "null";
  return "a " + type;
}

std::vector<std::string> schemaTypes(const json& s) {
  std::vector<std::string> types;
  if (!s.is_object() || !s.contains("type")) return types;
  const json& t = s["type"];
  if (t.is_string()) {
    types.push_back(t.get<std::string>());
  } else if (t.is_array()) {
    for (const json& e : t) types.push_back(e.get<std::string>());
  }
  return types;
}

/// " in [lo, hi]", " > lo", ... from the numeric bounds of a schema node; "" when unbounded.
std::string rangeText(const json& s) {
  std::string lo, hi;
  if (s.contains("minimum")) lo = "[" + s["minimum"].dump();
  if (s.contains("exclusiveMinimum")) lo = "(" + s["exclusiveMinimum"].dump();
  if (s.contains("maximum")) hi = s["maximum"].dump() + "]";
  if (s.contains("exclusiveMaximum")) hi = s["exclusiveMaximum"].dump() + ")";
  if (!lo.empty() && !hi.empty()) return " in " + lo + ", " + hi;
  if (!lo.empty()) return (lo[0] == '[' ? " >= " : " > ") + lo.substr(1);
  if (!hi.empty()) return (hi.back() == ']' ? " <= " : " < ") + hi.substr(0, hi.size() - 1);
  return "";
}

/// "an integer in [1, 8]", "a string or null": what a typed schema node accepts.
std::string typePhrase(const json& s) {
  std::string out;
  bool numeric = false;
  for (const std::string& t : schemaTypes(s)) {
    if (!out.empty()) out += " or ";
    out += typeNoun(t);
    numeric = numeric || t == "number" || t == "integer";
  }
  return numeric ? out + rangeText(s) : out;
}

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// The candidate closest to `word` when it is plausibly a typo of it.
std::optional<std::string> closest(const std::string& word,
                                   const std::vector<std::string>& candidates) {
  std::optional<std::string> best;
  size_t best_distance = std::numeric_limits<size_t>::max();
  for (const std::string& c : candidates) {
    const size_t d = editDistance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  if (best && best_distance <= std::max<size_t>(1, std::min(word.size(), best->size()) / 3))
    return best;
  return std::nullopt;
}

std::string joined(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

// Sort key of a pointer: tokens, numeric ones compared as numbers.
bool pointerLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const size_t ie = std::min(a.find('/', i + 1), a.size());
    const size_t je = std::min(b.find('/', j + 1), b.size());
    const std::string ta = a.substr(i + 1, ie - i - 1), tb = b.substr(j + 1, je - j - 1);
    if (ta != tb) {
      const bool na = !ta.empty() && ta.find_first_not_of("0123456789") == std::string::npos;
      const bool nb = !tb.empty() && tb.find_first_not_of("0123456789") == std::string::npos;
      if (na && nb) return ta.size() != tb.size() ? ta.size() < tb.size() : ta < tb;
      if (na != nb) return na;
      return ta < tb;
    }
    i = ie;
    j = je;
  }
  return a.size() - i < b.size() - j;
}

/// Sorts by pointer (stable, so messages at one pointer keep their order) and drops duplicates.
void sortProblems(std::vector<SpecProblem>& problems) {
  std::vector<SpecProblem> unique;
  std::set<std::pair<std::string, std::string>> seen;
  for (SpecProblem& p : problems) {
    if (seen.insert({p.pointer, p.message}).second) unique.push_back(std::move(p));
  }
  std::stable_sort(unique.begin(), unique.end(), [](const SpecProblem& x, const SpecProblem& y) {
    return pointerLess(x.pointer, y.pointer);
  });
  problems = std::move(unique);
}

// ---------------------------------------------------------------------------------------------
// The schema walk.

const std::set<std::string>& supportedKeywords() {
  static const std::set<std::string> k = {
      "type", "enum", "const", "properties", "required", "additionalProperties", "items",
      "prefixItems", "minItems", "maxItems", "minimum", "maximum", "exclusiveMinimum",
      "exclusiveMaximum", "minLength", "maxLength", "pattern", "$ref", "allOf", "anyOf", "oneOf",
      "if", "then", "else",
      // annotations
      "$schema", "$id", "$defs", "$comment", "title", "description", "default", "examples"};
  return k;
}

class Walker {
 public:
  Walker(const json& root, const std::map<std::string, std::regex>& patterns)
      : root_(root), patterns_(patterns) {}

  void check(const json& s, const json& v, const std::string& ptr,
             std::vector<SpecProblem>& out) const {
    if (s.is_boolean()) {
      if (!s.get<bool>()) out.push_back({ptr, "no value is allowed here"});
      return;
    }
    if (s.contains("$ref")) check(resolve(s["$ref"].get<std::string>()), v, ptr, out);
    const std::vector<std::string> types = schemaTypes(s);
    if (!types.empty() && std::none_of(types.begin(), types.end(),
                                       [&](const std::string& t) { return typeMatches(t, v); })) {
      out.push_back({ptr, "expected " + typePhrase(s) + ", got " + shown(v)});
      return;
    }
    if (s.contains("const") && v != s["const"]) {
      out.push_back({ptr, "expected " + shown(s["const"]) + ", got " + shown(v)});
    }
    if (s.contains("enum")) checkEnum(s["enum"], v, ptr, out);
    if (v.is_number()) checkNumber(s, v, ptr, out);
    if (v.is_string()) checkString(s, v, ptr, out);
    if (v.is_object()) checkObject(s, v, ptr, out);
    if (v.is_array()) checkArray(s, v, ptr, out);
    if (s.contains("allOf")) {
      for (const json& sub : s["allOf"]) check(sub, v, ptr, out);
    }
    if (s.contains("if")) {
      if (valid(s["if"], v)) {
        if (s.contains("then")) check(s["then"], v, ptr, out);
      } else if (s.contains("else")) {
        check(s["else"], v, ptr, out);
      }
    }
    if (s.contains("anyOf")) checkAlternatives(s["anyOf"], false, v, ptr, out);
    if (s.contains("oneOf")) checkAlternatives(s["oneOf"], true, v, ptr, out);
  }

  bool valid(const json& s, const json& v) const {
    std::vector<SpecProblem> scratch;
    check(s, v, "", scratch);
    return scratch.empty();
  }

  const json& resolve(const std::string& ref) const {
    // The constructor checked that every $ref resolves.
    return root_.at(json::json_pointer(ref.substr(1)));
  }

  /// Follows top-level $refs so the alternatives' own keywords can be inspected.
  const json& deref(const json& s) const {
    const json* node = &s;
    for (int depth = 0;
         depth < 16 && node->is_object() && node->contains("$ref") && !node->contains("type");
         ++depth) {
      node = &resolve((*node)["$ref"].get<std::string>());
    }
    return *node;
  }

  /// What an alternative accepts, for "expected A or B" messages.
  std::string phrase(const json& branch) const {
    const json& s = deref(branch);
    if (!s.is_object()) return "a value";
    if (s.contains("const")) return shown(s["const"]);
    if (s.contains("enum")) return "one of " + enumList(s["enum"]);
    const std::vector<std::string> types = schemaTypes(s);
    if (types.size() == 1 && types[0] == "object" && s.contains("required") &&
        !s["required"].empty()) {
      std::string keys;
      for (const json& k : s["required"])
        keys += (keys.empty() ? "" : ", ") + json(k).dump() + ": ...";
      return "{" + keys + "}";
    }
    if (!types.empty()) return typePhrase(s);
    for (const char* combinator : {"oneOf", "anyOf"}) {
      if (s.contains(combinator)) {
        std::vector<std::string> parts;
        for (const json& b : s[combinator]) parts.push_back(phrase(b));
        return joined(parts, " or ");
      }
    }
    return "a value";
  }

 private:
  static std::string enumList(const json& values) {
    std::vector<std::string> items;
    for (const json& e : values) items.push_back(shown(e));
    return joined(items, ", ");
  }

  void checkEnum(const json& values, const json& v, const std::string& ptr,
                 std::vector<SpecProblem>& out) const {
    if (std::find(values.begin(), values.end(), v) != values.end()) return;
    std::string message = "expected one of " + enumList(values) + ", got " + shown(v);
    if (v.is_string()) {
      std::vector<std::string> names;
      for (const json& e : values) {
        if (e.is_string()) names.push_back(e.get<std::string>());
      }
      if (auto guess = closest(v.get<std::string>(), names))
        message += " (did you mean " + json(*guess).dump() + "?)";
    }
    out.push_back({ptr, message});
  }

  static void checkNumber(const json& s, const json& v, const std::string& ptr,
                          std::vector<SpecProblem>& out) {
    const double x = v.get<double>();
    bool ok = true;
    if (s.contains("minimum") && x < s["minimum"].get<double>()) ok = false;
    if (s.contains("maximum") && x > s["maximum"].get<double>()) ok = false;
    if (s.contains("exclusiveMinimum") && x <= s["exclusiveMinimum"].get<double>()) ok = false;
    if (s.contains("exclusiveMaximum") && x >= s["exclusiveMaximum"].get<double>()) ok = false;
    if (ok) return;
    const std::vector<std::string> types = schemaTypes(s);
    const std::string noun = types.size() == 1 ? typeNoun(types[0]) : "a number";
    out.push_back({ptr, "expected " + noun + rangeText(s) + ", got " + shown(v)});
  }

  void checkString(const json& s, const json& v, const std::string& ptr,
                   std::vector<SpecProblem>& out) const {
    const std::string& text = v.get_ref<const std::string&>();
    if (s.contains("minLength") && text.size() < s["minLength"].get<size_t>()) {
      const size_t n = s["minLength"].get<size_t>();
      out.push_back({ptr, n == 1 ? "expected a non-empty string"
                                 : "expected a string of at least " + std::to_string(n) +
                                       " characters, got " + shown(v)});
      return;
    }
    if (s.contains("maxLength") && text.size() > s["maxLength"].get<size_t>()) {
      out.push_back({ptr, "expected a string of at most " + s["maxLength"].dump() +
                              " characters, got " + std::to_string(text.size())});
      return;
    }
    if (s.contains("pattern")) {
      const std::string& pattern = s["pattern"].get_ref<const std::string&>();
      if (!std::regex_search(text, patterns_.at(pattern))) {
        out.push_back({ptr, "expected a string matching " + pattern + ", got " + shown(v)});
      }
    }
  }

  void checkObject(const json& s, const json& v, const std::string& ptr,
                   std::vector<SpecProblem>& out) const {
    if (s.contains("required")) {
      for (const json& key : s["required"]) {
        const std::string& k = key.get_ref<const std::string&>();
        if (!v.contains(k)) out.push_back({childPointer(ptr, k), "required key is missing"});
      }
    }
    const json* properties = s.contains("properties") ? &s["properties"] : nullptr;
    for (const auto& [key, value] : v.items()) {
      if (properties && properties->contains(key)) {
        check((*properties)[key], value, childPointer(ptr, key), out);
      } else if (s.contains("additionalProperties")) {
        const json& extra = s["additionalProperties"];
        if (extra.is_boolean() && !extra.get<bool>()) {
          std::vector<std::string> allowed;
          if (properties) {
            for (const auto& [name, unused] : properties->items()) allowed.push_back(name);
          }
          std::string message = "unknown key";
          if (auto guess = closest(key, allowed))
            message += " (did you mean " + json(*guess).dump() + "?)";
          message += allowed.empty() ? "; no keys are allowed here"
                                     : "; allowed: " + joined(allowed, ", ");
          out.push_back({childPointer(ptr, key), message});
        } else {
          check(extra, value, childPointer(ptr, key), out);
        }
      }
    }
  }

  void checkArray(const json& s, const json& v, const std::string& ptr,
                  std::vector<SpecProblem>& out) const {
    const size_t n = v.size();
    const auto items = [](size_t k) { return std::to_string(k) + (k == 1 ? " item" : " items"); };
    const bool has_min = s.contains("minItems"), has_max = s.contains("maxItems");
    const size_t lo = has_min ? s["minItems"].get<size_t>() : 0;
    const size_t hi = has_max ? s["maxItems"].get<size_t>() : std::numeric_limits<size_t>::max();
    if (n < lo || n > hi) {
      std::string expected = has_min && has_max && lo == hi ? "exactly " + items(lo)
                             : n < lo                       ? "at least " + items(lo)
                                                            : "at most " + items(hi);
      out.push_back({ptr, "expected " + expected + ", got " + std::to_string(n)});
    }
    size_t first = 0;
    if (s.contains("prefixItems")) {
      const json& prefix = s["prefixItems"];
      for (; first < prefix.size() && first < n; ++first)
        check(prefix[first], v[first], childPointer(ptr, first), out);
      first = prefix.size();
    }
    if (s.contains("items")) {
      for (size_t i = first; i < n; ++i) check(s["items"], v[i], childPointer(ptr, i), out);
    }
  }

  /// How well an alternative fits the value before validating it: 0 wrong JSON type, 1 number
  /// for integer, 2 right type; +2 when its required keys are all present; +2 when its const
  /// properties (discriminators such as "kind") all match.
  int fit(const json& branch, const json& v, bool& has_required) const {
    const json& s = deref(branch);
    has_required = false;
    if (!s.is_object()) return 2;
    int score = 2;
    const std::vector<std::string> types = schemaTypes(s);
    if (!types.empty()) {
      if (std::any_of(types.begin(), types.end(),
                      [&](const std::string& t) { return typeMatches(t, v); })) {
        score = 2;
      } else if (v.is_number() && std::find(types.begin(), types.end(), "integer") != types.end()) {
        score = 1;
      } else {
        return 0;
      }
    }
    if (!v.is_object()) return score;
    if (s.contains("required") && !s["required"].empty()) {
      has_required = true;
      const json& req = s["required"];
      if (std::all_of(req.begin(), req.end(),
                      [&](const json& k) { return v.contains(k.get<std::string>()); }))
        score += 2;
    }
    if (s.contains("properties")) {
      bool any = false, all = true;
      for (const auto& [key, sub] : s["properties"].items()) {
        if (!sub.is_object() || !sub.contains("const")) continue;
        any = true;
        all = all && v.contains(key) && v[key] == sub["const"];
      }
      if (any && all) score += 2;
    }
    return score;
  }

  void checkAlternatives(const json& branches, bool exactly_one, const json& v,
                         const std::string& ptr, std::vector<SpecProblem>& out) const {
    std::vector<std::vector<SpecProblem>> results(branches.size());
    size_t matched = 0;
    for (size_t i = 0; i < branches.size(); ++i) {
      check(branches[i], v, ptr, results[i]);
      if (results[i].empty()) ++matched;
    }
    if (matched == 1 || (matched > 1 && !exactly_one)) return;
    if (matched > 1) {
      out.push_back({ptr, "matches more than one alternative (" + std::to_string(matched) + ")"});
      return;
    }
    int best_fit = -1;
    size_t best = 0;
    bool any_keyed_fit = false, any_keyed = false;
    for (size_t i = 0; i < branches.size(); ++i) {
      bool has_required = false;
      const int f = fit(branches[i], v, has_required);
      if (has_required) {
        any_keyed = true;
        if (f >= 4) any_keyed_fit = true;
      }
      if (f > best_fit || (f == best_fit && results[i].size() < results[best].size())) {
        best_fit = f;
        best = i;
      }
    }
    // No alternative of the value's type, or an object none of whose keyed forms it names:
    // list what would have been accepted.
    if (best_fit == 0 || (v.is_object() && any_keyed && !any_keyed_fit && best_fit < 4)) {
      std::vector<std::string> parts, keys;
      for (const json& b : branches) {
        parts.push_back(phrase(b));
        const json& d = deref(b);
        if (d.is_object() && d.contains("required")) {
          for (const json& k : d["required"]) keys.push_back(k.get<std::string>());
        }
      }
      std::string message = "expected " + joined(parts, " or ") + ", got " + shown(v);
      if (v.is_object() && v.size() == 1) {
        if (auto guess = closest(v.begin().key(), keys))
          message += " (did you mean " + json(*guess).dump() + "?)";
      }
      out.push_back({ptr, message});
      return;
    }
    out.insert(out.end(), results[best].begin(), results[best].end());
  }

  const json& root_;
  const std::map<std::string, std::regex>& patterns_;
};

void checkSchemaNode(const json& root, const json& s, const std::string& ptr,
                     std::map<std::string, std::regex>& patterns) {
  if (s.is_boolean()) return;
  if (!s.is_object())
    throw Error("JSON Schema: " + ptr + ": expected a schema object or boolean, got " + shown(s));
  for (const auto& [key, value] : s.items()) {
    if (!supportedKeywords().count(key))
      throw Error("JSON Schema: " + ptr + ": unsupported keyword '" + key + "'");
  }
  if (s.contains("$ref")) {
    const json& ref = s["$ref"];
    if (!ref.is_string() || ref.get<std::string>().rfind('#', 0) != 0) {
      throw Error("JSON Schema: " + ptr +
                  "/$ref: only local references '#/...' are supported, got " + shown(ref));
    }
    const json::json_pointer target(ref.get<std::string>().substr(1));
    if (!root.contains(target))
      throw Error("JSON Schema: " + ptr + "/$ref: " + ref.get<std::string>() + " does not resolve");
  }
  if (s.contains("pattern")) {
    const std::string pattern = s["pattern"].get<std::string>();
    try {
      patterns.emplace(pattern, std::regex(pattern, std::regex::ECMAScript));
    } catch (const std::regex_error& e) {
      throw Error("JSON Schema: " + ptr + "/pattern: invalid regular expression " + pattern + ": " +
                  e.what());
    }
  }
  for (const char* map_key : {"properties", "$defs"}) {
    if (s.contains(map_key)) {
      for (const auto& [key, sub] : s[map_key].items()) {
        checkSchemaNode(root, sub, childPointer(childPointer(ptr, map_key), key), patterns);
      }
    }
  }
  for (const char* single : {"items", "additionalProperties", "if", "then", "else"}) {
    if (s.contains(single)) checkSchemaNode(root, s[single], childPointer(ptr, single), patterns);
  }
  for (const char* list : {"prefixItems", "allOf", "anyOf", "oneOf"}) {
    if (s.contains(list)) {
      for (size_t i = 0; i < s[list].size(); ++i) {
        checkSchemaNode(root, s[list][i], childPointer(childPointer(ptr, list), i), patterns);
      }
    }
  }
}

}  // namespace

SchemaValidator::SchemaValidator(nlohmann::json schema) : schema_(std::move(schema)) {
  checkSchemaNode(schema_, schema_, "", patterns_);
}

const SchemaValidator& SchemaValidator::specSchema() {
  static const SchemaValidator validator = [] {
    try {
      return SchemaValidator(json::parse(embedded::specSchemaText()));
    } catch (const json::parse_error& e) {
      throw Error(std::string("scenes/schema/spec.schema.json (compiled in): ") + e.what());
    }
  }();
  return validator;
}

std::vector<SpecProblem> SchemaValidator::validate(const nlohmann::json& doc) const {
  std::vector<SpecProblem> problems;
  Walker(schema_, patterns_).check(schema_, doc, "", problems);
  sortProblems(problems);
  return problems;
}

// ---------------------------------------------------------------------------------------------
// Semantic checks the schema cannot express.

namespace {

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

}  // namespace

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

// ---------------------------------------------------------------------------------------------
// The authoring prompt: vocabulary from the schema, the robot's reach, placeholders.

namespace {

using ordered_json = nlohmann::ordered_json;

std::string afterColon(const std::string& text) {
  const size_t at = text.find(": ");
  return at == std::string::npos ? text : text.substr(at + 2);
}

/// "a length in metres, > 0 and <= 5" from a property's $ref'd value class.
std::string valueClass(const ordered_json& defs, const ordered_json& property) {
  if (property.contains("$ref")) {
    const std::string name =
        property["$ref"].get<std::string>().substr(std::string("#/$defs/").size());
    if (name == "id") return "an object id";
    if (name == "surface") return "a surface name";
    // The first alternative is the constant: "a number in (0, 5]" or "an integer in [1, 8]".
    const ordered_json& forms = defs[name]["oneOf"];
    const json constant = json::parse(forms.at(0).dump());
    const bool integer = schemaTypes(constant) == std::vector<std::string>{"integer"};
    return typePhrase(constant) + (integer ? " (or int/choice)" : " (or a distribution)");
  }
  if (property.contains("enum")) {
    std::vector<std::string> values;
    for (const auto& e : property["enum"]) values.push_back(e.dump());
    return "one of " + joined(values, ", ");
  }
  if (property.contains("type")) {
    const std::string t = property["type"].get<std::string>();
    std::string out = typeNoun(t);
    if (t == "number" || t == "integer")
      out += rangeText(json::parse(property.dump())) + ", a constant";
    return out;
  }
  return "a value";
}

void listProperties(std::ostringstream& out, const ordered_json& defs, const ordered_json& node,
                    const std::string& indent, const std::set<std::string>& skip = {}) {
  std::set<std::string> required;
  if (node.contains("required")) {
    for (const auto& r : node["required"]) required.insert(r.get<std::string>());
  }
  for (const auto& [key, property] : node["properties"].items()) {
    if (skip.count(key)) continue;
    out << indent << "- `" << key << "`";
    if (required.count(key)) {
      out << " (required)";
    } else if (property.contains("default")) {
      out << " [default " << property["default"].dump() << "]";
    }
    out << ": " << property.value("description", "") << " — " << valueClass(defs, property) << "\n";
  }
}

std::string fixed(double x, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, x);
  return buffer;
}

std::string readText(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open " + what);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string renderExample(const std::string& path, size_t number) {
  json doc;
  const std::vector<SpecProblem> problems = readSpec(path, doc);
  if (!problems.empty()) {
    throw Error(formatProblem(path, problems.front()) + " (an example must be a valid spec; " +
                std::to_string(problems.size()) + " problem(s))");
  }
  if (doc.value("split", "") != "train") {
    throw Error(path +
                ": /split: a held-out spec cannot be an example (held-out families stay unseen)");
  }
  std::string text = readText(path, "the example spec");
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  return "Example " + std::to_string(number) + " (family `" + doc["name"].get<std::string>() +
         "`):\n\n```json\n" + text + "\n```\n";
}

}  // namespace

std::string specVocabulary() {
  const ordered_json schema = ordered_json::parse(embedded::specSchemaText());
  const ordered_json& defs = schema["$defs"];
  std::ostringstream out;
  out << "**Numbers.** Wherever a number is expected (except weights and the `problems` fields, "
         "which are "
         "constants) write a constant or a distribution, sampled per scene (per copy for objects "
         "with `count`):\n"
         "`0.4` | `{\"uniform\": [lo, hi]}` | `{\"normal\": {\"mean\": m, \"std\": s, \"min\": a, "
         "\"max\": b}}` "
         "(clamped to [a, b]) | `{\"choice\": [v1, v2, ...]}` | `{\"int\": [lo, hi]}` (inclusive). "
         "Integer fields take a constant integer, `int` or `choice` of integers. lo <= hi, min <= "
         "max, std >= 0.\n\n";
  out << "**Object kinds** (`kind`, then its `params`; unknown params are errors). Local frame: "
         "origin at the "
         "centre of the footprint on the bottom face, z up, front (open side) towards local -x.\n";
  for (const auto& kind : defs["object"]["properties"]["kind"]["enum"]) {
    const std::string k = kind.get<std::string>();
    const ordered_json& params = defs["params_" + k];
    const std::string surfaces = surfaceList(k);
    out << "- `" << k << "`: " << afterColon(params.value("description", ""))
        << " Surfaces: " << (surfaces.empty() ? "none" : surfaces) << ".\n";
    listProperties(out, defs, params, "  ");
  }
  out << "\n**Object keys**: `id` (required, unique), `kind` (required), `count` [1] (copies, "
         "named id_0, id_1, ...), "
         "`params` (required), `place` (required).\n";
  out << "\n**Placements** (`place`; `relation` decides the other keys):\n";
  for (const auto& relation : defs["placement"]["properties"]["relation"]["enum"]) {
    const std::string r = relation.get<std::string>();
    const ordered_json& p = defs["place_" + r];
    out << "- `\"relation\": \"" << r << "\"`: " << afterColon(p.value("description", "")) << "\n";
    listProperties(out, defs, p, "  ", {"relation"});
  }
  out << "\n**Surfaces**: `top`, `level` (a random storage level), `level:K` (level K, 0 = lowest; "
         "K below the "
         "object's levels, rows for a cubby), `floor` (inner floor of a bin or of a pulled-out "
         "drawer). "
         "Which kinds offer which are listed with the kinds above.\n";
  out << "\n**Targets** (regions where goal poses of the tool point are sampled):\n";
  listProperties(out, defs, defs["target"], "");
  out << "\n**Problems** (optional):\n";
  listProperties(out, defs, defs["problems"], "");
  return out.str();
}

RobotReach estimateReach(const RobotModel& robot, int samples, uint64_t seed) {
  if (samples < 1)
    throw Error("estimateReach: samples must be >= 1, got " + std::to_string(samples));
  Rng rng(seed);
  KinematicsData data(robot);
  RobotReach reach;
  reach.z_min_m = std::numeric_limits<double>::infinity();
  reach.z_max_m = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < samples; ++i) {
    // randomConfiguration stays within the limits, so the unchecked FK is exact here.
    forwardKinematicsUnchecked(robot, data, robot.randomConfiguration(rng));
    const Eigen::Vector3d p = endEffectorPose(robot, data).translation();
    reach.horizontal_m = std::max(reach.horizontal_m, std::hypot(p.x(), p.y()));
    reach.z_min_m = std::min(reach.z_min_m, p.z());
    reach.z_max_m = std::max(reach.z_max_m, p.z());
  }
  return reach;
}

std::string defaultPromptTemplatePath() {
  return std::string(FMP_SCENES_DIR) + "/prompts/new_family.md";
}

std::vector<std::string> defaultPromptExamples() {
  return {std::string(FMP_SCENES_DIR) + "/specs/tabletop_clutter.json",
          std::string(FMP_SCENES_DIR) + "/specs/shelf_wide.json"};
}

std::string renderSpecPrompt(const std::string& template_text, const std::string& template_name,
                             const PromptInputs& inputs) {
  const RobotReach& r = inputs.reach;
  // Comfortable target region: well inside the reach sphere around the shoulder, so goals keep
  // IK solutions with room to spare (for the UR5e: 0.3-0.8 m out, -0.2-0.9 m up).
  const double centre_z = 0.5 * (r.z_min_m + r.z_max_m), radius_z = 0.5 * (r.z_max_m - r.z_min_m);
  const auto down05 = [](double x) { return std::floor(x * 20 + 1e-9) / 20; };
  std::map<std::string, std::string> values = {
      {"robot_name", inputs.robot_name},
      {"reach_m", fixed(r.horizontal_m, 2)},
      {"z_range_m", fixed(r.z_min_m, 2) + " to " + fixed(r.z_max_m, 2)},
      {"target_r_min_m", "0.30"},
      {"target_r_max_m", fixed(down05(0.85 * r.horizontal_m), 2)},
      {"target_z_min_m", fixed(-down05(0.4 * radius_z - centre_z), 2)},
      {"target_z_max_m", fixed(down05(centre_z + 0.78 * radius_z), 2)},
      {"base_clear_m", "0.20"},
      {"vocabulary", specVocabulary()},
      {"schema", std::string(embedded::specSchemaText())},
      {"hint",
       inputs.hint.empty()
           ? "(none: choose a realistic manipulation workspace that the examples do not cover)"
           : inputs.hint}};
  std::string all_examples;
  for (size_t i = 0; i < inputs.examples.size(); ++i) {
    const std::string block = renderExample(inputs.examples[i], i + 1);
    values["example_" + std::to_string(i + 1)] = block;
    all_examples += (i ? "\n" : "") + block;
  }
  values["examples"] = all_examples.empty() ? "(no examples)" : all_examples;

  std::string out;
  size_t pos = 0;
  // The template's leading comment is for its maintainers, not for the model.
  if (template_text.rfind("<!--", 0) == 0) {
    const size_t end = template_text.find("-->");
    if (end != std::string::npos) pos = template_text.find_first_not_of("\r\n", end + 3);
    if (pos == std::string::npos) pos = template_text.size();
  }
  while (true) {
    const size_t open = template_text.find("{{", pos);
    if (open == std::string::npos) break;
    const size_t close = template_text.find("}}", open + 2);
    if (close == std::string::npos)
      throw Error(template_name + ": unterminated placeholder at byte " + std::to_string(open));
    const std::string name = template_text.substr(open + 2, close - open - 2);
    const auto it = values.find(name);
    if (it == values.end()) {
      if (name.rfind("example_", 0) == 0) {
        throw Error(template_name + ": placeholder {{" + name + "}} needs more examples than the " +
                    std::to_string(inputs.examples.size()) + " given");
      }
      throw Error(template_name + ": unknown placeholder {{" + name + "}}");
    }
    out += template_text.substr(pos, open - pos) + it->second;
    pos = close + 2;
  }
  return out + template_text.substr(pos);
}

}  // namespace fmp::generator
