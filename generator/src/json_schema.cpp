// The spec JSON Schema validator: a generic walker over the subset of draft 2020-12 the spec
// schema uses, and the text helpers its messages share with spec_checks.cpp and spec_prompt.cpp.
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

namespace fmp::generator::spec_detail {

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

}  // namespace fmp::generator::spec_detail

namespace fmp::generator {
using namespace spec_detail;
namespace {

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

}  // namespace fmp::generator
