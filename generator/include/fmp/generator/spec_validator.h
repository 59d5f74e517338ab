// Scene-spec validation: a JSON Schema (subset) validator, the spec's semantic checks, the LLM
// prompt.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp::generator {

/// One thing wrong with a spec document.
struct SpecProblem {
  std::string pointer;  ///< JSON pointer of the offending value ("" is the whole document)
  std::string message;  ///< what was expected and what was found, e.g. "expected an integer in [1,
                        ///< 8], got 12"

  bool operator==(const SpecProblem& other) const {
    return pointer == other.pointer && message == other.message;
  }
};

/// Validates JSON documents against a JSON Schema (draft 2020-12) restricted to the subset the
/// spec schema uses: type (incl. "integer", type lists), enum, const, properties, required,
/// additionalProperties (false or a schema), items, prefixItems, minItems, maxItems, minimum,
/// maximum, exclusiveMinimum, exclusiveMaximum, minLength, maxLength, pattern (ECMAScript regex),
/// $ref to "#/..." pointers (e.g. "#/$defs/x"), allOf, anyOf, oneOf, if/then/else. Annotations
/// ($schema, $id, $defs, $comment, title, description, default, examples) are ignored.
/// For anyOf/oneOf it reports the problems of the alternative that fits the value best (same JSON
/// type, its required keys present, its const discriminators equal, fewest problems), or one
/// "expected A or B, got V" problem when no alternative has the value's type.
class SchemaValidator {
 public:
  /// Throws fmp::Error naming the schema pointer when the schema uses an unsupported keyword, a
  /// $ref that does not resolve, or an invalid pattern.
  explicit SchemaValidator(nlohmann::json schema);

  /// The compiled-in scenes/schema/spec.schema.json.
  static const SchemaValidator& specSchema();

  const nlohmann::json& schema() const { return schema_; }

  /// Every problem of `doc`, sorted by pointer (array indices numerically), duplicates removed.
  std::vector<SpecProblem> validate(const nlohmann::json& doc) const;

 private:
  nlohmann::json schema_;
  std::map<std::string, std::regex> patterns_;  ///< every `pattern`, compiled once
};

/// Schema problems plus the checks the schema cannot express: object ids and target ids unique;
/// `support`/`container`/`wall` name an object defined earlier in `objects` (`wall` one of kind
/// wall) and target `object` any object; lo <= hi in uniform/int, min <= max in normal; surfaces
/// offered by the referenced object's kind (scenes/README.md); `level:K` below the object's
/// number of levels (rows for a cubby) when that is known; weights not all 0. Sorted by pointer.
std::vector<SpecProblem> validateSpec(const nlohmann::json& spec);

/// Reads and validates a spec file. A missing file or a JSON syntax error (with line and column)
/// is returned as a problem at pointer "", as are duplicate keys (at the key's pointer).
std::vector<SpecProblem> validateSpecFile(const std::string& path);

/// "PATH: POINTER: MESSAGE" ("/" stands for the empty pointer).
std::string formatProblem(const std::string& path, const SpecProblem& problem);

/// Reads a spec file and returns the document. Throws fmp::Error listing every problem, one per
/// line, each "PATH: POINTER: MESSAGE".
nlohmann::json loadValidSpec(const std::string& path);

/// Surfaces the kind offers ("top", "level", "floor"); empty for an unknown kind.
std::vector<std::string> surfacesOfKind(const std::string& kind);

/// The spec vocabulary as Markdown, generated from the schema: number forms, object kinds with
/// their params and defaults, the surfaces each kind offers, placements, target orientations.
std::string specVocabulary();

/// Reach of a robot's end effector estimated from random configurations, in its base frame.
struct RobotReach {
  double horizontal_m{0};  ///< largest distance of the tool from the base z axis
  double z_min_m{0};       ///< lowest tool height
  double z_max_m{0};       ///< highest tool height
};

/// Samples `samples` uniform configurations from `seed` (deterministic) and returns the extent
/// of the end-effector origin. Throws fmp::Error when samples < 1.
RobotReach estimateReach(const RobotModel& robot, int samples = 20000, uint64_t seed = 1);

/// What fills the prompt template's placeholders.
struct PromptInputs {
  std::string robot_name;
  RobotReach reach;
  std::string hint;                   ///< the requested kind of workspace; may be empty
  std::vector<std::string> examples;  ///< spec files shown as examples (training specs only)
};

/// scenes/prompts/new_family.md in the source tree.
std::string defaultPromptTemplatePath();
/// The two training specs shown by default.
std::vector<std::string> defaultPromptExamples();

/// Fills `{{name}}` placeholders of the template text: robot_name, reach_m, z_range_m,
/// target_r_min_m, target_r_max_m, target_z_min_m, target_z_max_m (a comfortable goal region
/// derived from the reach), base_clear_m, vocabulary, schema, hint, examples (all of them) and
/// example_N (the N-th, from 1). A leading `<!-- ... -->` comment is dropped. Throws fmp::Error
/// naming the template on an unknown placeholder or an {{example_N}} without an example, and
/// naming the example when it is missing, invalid or a held-out spec.
std::string renderSpecPrompt(const std::string& template_text, const std::string& template_name,
                             const PromptInputs& inputs);

}  // namespace fmp::generator
