// What the spec validator's three files share (not installed): json_schema.cpp defines the text
// helpers of its messages, spec_checks.cpp the spec reader and the surface list, spec_prompt.cpp
// uses both.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/generator/spec_validator.h"

namespace fmp::embedded {
/// scenes/schema/spec.schema.json, compiled in.
const char* specSchemaText();
}  // namespace fmp::embedded

namespace fmp::generator::spec_detail {

using nlohmann::json;

// json_schema.cpp
/// `ptr` extended by one object key (escaped) or array index.
std::string childPointer(const std::string& ptr, const std::string& key);
std::string childPointer(const std::string& ptr, size_t index);
/// A value as JSON text, shortened so a message stays on one readable line.
std::string shown(const json& value);
/// 's' in single quotes.
std::string singleQuoted(const std::string& s);
/// "an integer", "a string", ...: the noun of a JSON Schema type.
std::string typeNoun(const std::string& type);
/// The types a schema node allows ("type" as a string or a list).
std::vector<std::string> schemaTypes(const json& s);
/// " in [lo, hi]", " > lo", ... from the numeric bounds of a schema node; "" when unbounded.
std::string rangeText(const json& s);
/// "an integer in [1, 8]", "a string or null": what a typed schema node accepts.
std::string typePhrase(const json& s);
std::string joined(const std::vector<std::string>& items, const std::string& separator);
/// Sorts by pointer (stable, so messages at one pointer keep their order) and drops duplicates.
void sortProblems(std::vector<SpecProblem>& problems);

// spec_checks.cpp
/// The surfaces a kind offers, as the vocabulary lists them ("top, level, level:K").
std::string surfaceList(const std::string& kind);
/// Reads and validates a spec file into `doc`; its problems (a missing file, a syntax error with
/// line and column, duplicate keys, schema and semantic problems).
std::vector<SpecProblem> readSpec(const std::string& path, json& doc);

}  // namespace fmp::generator::spec_detail
