// The authoring prompt: the vocabulary generated from the schema and the kind table, the robot's
// reach, and the template's placeholders.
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

#ifndef FMP_SCENES_DIR
#define FMP_SCENES_DIR "scenes"
#endif

namespace fmp::generator {
using namespace spec_detail;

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
