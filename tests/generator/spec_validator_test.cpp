// Tests of the spec schema, its validator, the semantic checks, the shipped specs and the prompt.
#include "fmp/generator/spec_validator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "fmp/core/error.h"
#include "fmp/core/robot_model.h"
#include "fmp/generator/objects.h"

namespace fmp::generator {

// Readable gtest output for problem lists.
void PrintTo(const SpecProblem& p, std::ostream* os) {
  *os << "{" << p.pointer << ": " << p.message << "}";
}

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSource = FMP_SOURCE_DIR;

/// A small valid spec the tests break one piece at a time.
json minimalSpec() {
  return json::parse(R"({
    "name": "tiny", "description": "A table and a mug.", "split": "train", "ground_z": -0.7,
    "objects": [
      {"id": "table", "kind": "table", "params": {"width": 1.0, "depth": 0.6, "height": 0.72},
       "place": {"relation": "from_base", "distance": 0.6, "bearing_deg": 0}},
      {"id": "mug", "kind": "cylinder", "params": {"radius": 0.04, "height": 0.1},
       "place": {"relation": "on", "support": "table"}}
    ],
    "targets": [{"id": "top", "object": "table"}]
  })");
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const fs::path path = fs::temp_directory_path() / ("fmp_spec_validator_test_" + name);
  std::ofstream(path) << text;
  return path.string();
}

std::vector<fs::path> jsonFiles(const std::string& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string describe(const std::vector<SpecProblem>& problems) {
  std::string out;
  for (const SpecProblem& p : problems) out += formatProblem("spec", p) + "\n";
  return out;
}

TEST(SpecValidatorTest, MinimalSpecIsValid) {
  EXPECT_EQ(validateSpec(minimalSpec()), std::vector<SpecProblem>{})
      << describe(validateSpec(minimalSpec()));
}

TEST(SpecValidatorTest, EveryShippedSpecValidates) {
  const std::vector<fs::path> train = jsonFiles(kSource + "/scenes/specs");
  const std::vector<fs::path> heldout = jsonFiles(kSource + "/scenes/heldout");
  EXPECT_GE(train.size(), 10u);
  std::set<std::string> names;
  for (const auto& [files, split] : {std::pair{train, "train"}, std::pair{heldout, "heldout"}}) {
    for (const fs::path& file : files) {
      const std::vector<SpecProblem> problems = validateSpecFile(file.string());
      EXPECT_TRUE(problems.empty()) << file << ":\n" << describe(problems);
      const json spec = loadValidSpec(file.string());
      EXPECT_EQ(spec["split"], split) << file;
      EXPECT_EQ(spec["name"], file.stem().string()) << file;
      EXPECT_TRUE(names.insert(spec["name"].get<std::string>()).second)
          << "duplicate family " << spec["name"];
    }
  }
  std::set<std::string> heldout_names;
  for (const fs::path& file : heldout) heldout_names.insert(file.stem().string());
  EXPECT_EQ(heldout_names,
            (std::set<std::string>{"tabletop", "box", "bins", "shelf1", "shelf2", "shelf3"}));
}

TEST(SpecValidatorTest, BadSpecListsEveryProblemSortedByPointer) {
  const std::vector<SpecProblem> expected = {
      {"/description", "required key is missing"},
      {"/name", "expected a string matching ^[a-z0-9_]+$, got \"Bad Spec\""},
      {"/objects/0/colour", "unknown key; allowed: count, id, kind, params, place"},
      {"/objects/0/params/depth/uniform", "expected lo <= hi, got [0.8,0.6]"},
      {"/objects/0/params/levels",
       "unknown key; allowed: depth, height, leg_width, top_thickness, width"},
      {"/objects/0/place/bearing_deg", "expected a number in [-360, 360], got 400"},
      {"/objects/1/params/dividers", "expected an integer in [0, 8], got 2.5"},
      {"/objects/1/params/levels", "expected an integer in [1, 8], got 12"},
      {"/objects/2/params/height",
       "expected a number in (0, 5] or {\"uniform\": ...} or {\"normal\": ...} or {\"choice\": "
       "...} or "
       "{\"int\": ...}, got {\"unifrom\":[0.08,0.12]} (did you mean \"uniform\"?)"},
      {"/objects/2/place/support",
       "no object with id 'tabel' defined before this one (earlier objects: table, shelf)"},
      {"/objects/3/id", "duplicate id 'mug' (first used by /objects/2)"},
      {"/objects/3/kind",
       "expected one of \"box\", \"cylinder\", \"sphere\", \"capsule\", \"table\", \"shelf\", "
       "\"bin\", \"cubby\", "
       "\"cabinet\", \"drawer\", \"dresser\", \"wall\", got \"boxx\" (did you mean \"box\"?)"},
      {"/objects/3/place/container",
       "'table' (table) has no surface 'floor' (the default); a table offers: top"},
      {"/split", "expected one of \"train\", \"heldout\", got \"training\""},
      {"/targets/0/orientation",
       "expected one of \"top_down\", \"horizontal_in\", \"free\", got \"sideways\""},
      {"/targets/1/object", "no object with id 'tabel' (objects: table, shelf, mug)"},
      {"/targets/3/height", "expected a number in [0, 5], got -0.1"},
      {"/targets/3/object",
       "'mug' (cylinder) has no surface 'top' (the default); a cylinder offers none"},
  };
  const std::vector<SpecProblem> dut =
      validateSpecFile(std::string(FMP_TEST_DATA_DIR) + "/specs/bad_spec.json");
  EXPECT_EQ(dut, expected) << describe(dut);
}

TEST(SpecValidatorTest, UnknownKeyIsAnError) {
  json spec = minimalSpec();
  spec["objects"][1]["params"]["colour"] = "red";
  spec["extra"] = 1;
  const std::vector<SpecProblem> expected = {
      {"/extra",
       "unknown key; allowed: description, ground_z, name, objects, problems, robot_base, split, "
       "targets"},
      {"/objects/1/params/colour", "unknown key; allowed: height, radius"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, MissingParamIsReportedAtItsPointer) {
  json spec = minimalSpec();
  spec["objects"][0]["params"].erase("depth");
  spec["objects"][0]["params"]["heigth"] = 0.7;
  const std::vector<SpecProblem> expected = {{"/objects/0/params/depth", "required key is missing"},
                                             {"/objects/0/params/heigth",
                                              "unknown key (did you mean \"height\"?); allowed: "
                                              "depth, height, leg_width, top_thickness, width"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, MalformedJsonGivesLineAndColumn) {
  const std::string path =
      writeTemp("malformed.json", "{\n  \"name\": \"x\",\n  \"split\" \"train\"\n}\n");
  const std::vector<SpecProblem> dut = validateSpecFile(path);
  ASSERT_EQ(dut.size(), 1u);
  EXPECT_EQ(dut[0].pointer, "");
  EXPECT_EQ(dut[0].message.rfind("invalid JSON at line 3, column ", 0), 0u) << dut[0].message;
  EXPECT_NE(dut[0].message.find("expected ':'"), std::string::npos) << dut[0].message;
  EXPECT_THROW(loadValidSpec(path), Error);
}

TEST(SpecValidatorTest, MissingFileIsAProblem) {
  const std::vector<SpecProblem> dut =
      validateSpecFile(kSource + "/scenes/specs/no_such_family.json");
  EXPECT_EQ(dut, (std::vector<SpecProblem>{{"", "cannot open the file"}}));
}

TEST(SpecValidatorTest, DuplicateKeyIsReported) {
  const std::string path =
      writeTemp("duplicate.json", minimalSpec().dump().insert(1, "\"split\": \"heldout\", "));
  const std::vector<SpecProblem> dut = validateSpecFile(path);
  EXPECT_EQ(
      dut,
      (std::vector<SpecProblem>{{"/split", "duplicate key (only the last value would be kept)"}}));
}

TEST(SpecValidatorTest, UnknownTargetObjectListsTheIds) {
  json spec = minimalSpec();
  spec["targets"].push_back({{"id", "other"}, {"object", "tabel"}});
  const std::vector<SpecProblem> expected = {
      {"/targets/1/object", "no object with id 'tabel' (objects: table, mug)"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, PlacementMustReferToAnEarlierObject) {
  json spec = minimalSpec();
  std::swap(spec["objects"][0], spec["objects"][1]);
  const std::vector<SpecProblem> expected = {
      {"/objects/0/place/support",
       "object 'table' is defined later (/objects/1); objects are placed in order, so move it "
       "before this one"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, UniformWithLoAboveHiIsReported) {
  json spec = minimalSpec();
  spec["objects"][0]["params"]["width"] = {{"uniform", {1.2, 0.9}}};
  spec["objects"][0]["params"]["height"] = {
      {"normal", {{"mean", 0.7}, {"std", -0.1}, {"min", 0.8}, {"max", 0.6}}}};
  spec["objects"][1]["count"] = {{"int", {3, 1}}};
  const std::vector<SpecProblem> expected = {
      {"/objects/0/params/height/normal", "expected min <= max, got min 0.8 and max 0.6"},
      {"/objects/0/params/height/normal/std", "expected a number in [0, 10], got -0.1"},
      {"/objects/0/params/width/uniform", "expected lo <= hi, got [1.2,0.9]"},
      {"/objects/1/count/int", "expected lo <= hi, got [3,1]"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, IntegerFieldsRejectRealDistributions) {
  json spec = minimalSpec();
  spec["objects"][1]["count"] = {{"uniform", {1, 3}}};
  const std::vector<SpecProblem> dut = validateSpec(spec);
  ASSERT_EQ(dut.size(), 1u) << describe(dut);
  EXPECT_EQ(dut[0].pointer, "/objects/1/count");
  EXPECT_EQ(dut[0].message,
            "expected an integer in [0, 50] or {\"int\": ...} or {\"choice\": ...}, got "
            "{\"uniform\":[1,3]}");
}

TEST(SpecValidatorTest, SurfacesAndLevelsFollowTheKind) {
  json spec = minimalSpec();
  spec["objects"].push_back(json::parse(R"({"id": "shelf", "kind": "shelf",
      "params": {"width": 0.8, "depth": 0.3, "height": 1.4, "levels": {"int": [3, 5]}},
      "place": {"relation": "from_base", "distance": 0.7, "bearing_deg": 60}})"));
  spec["objects"].push_back(json::parse(R"({"id": "bin", "kind": "bin",
      "params": {"width": 0.3, "depth": 0.2, "height": 0.15}, "place": {"relation": "on", "support": "table"}})"));
  spec["targets"] = json::parse(R"([
      {"id": "a", "object": "shelf", "surface": "level:5", "orientation": "horizontal_in"},
      {"id": "b", "object": "shelf", "surface": "level:3", "orientation": "horizontal_in"},
      {"id": "c", "object": "shelf", "surface": "level:2", "orientation": "horizontal_in"},
      {"id": "d", "object": "bin"},
      {"id": "e", "object": "bin", "surface": "floor"},
      {"id": "f", "object": "table", "surface": "floor"}])");
  const std::vector<SpecProblem> expected = {
      {"/targets/0/surface",
       "level 5 does not exist: 'shelf' (shelf) has at most 5 levels (levels 0 to 4)"},
      {"/targets/1/surface",
       "level 3 may not exist: 'shelf' (shelf) has as few as 3 levels (levels is {\"int\":[3,5]})"},
      {"/targets/3/object",
       "'bin' (bin) has no surface 'top' (the default): its lid is 0 (set \"lid\": 1, or use "
       "'floor')"},
      {"/targets/5/surface", "'table' (table) has no surface 'floor'; a table offers: top"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, AgainstWallNeedsAWall) {
  json spec = minimalSpec();
  spec["objects"][1]["place"] = {{"relation", "against_wall"}, {"wall", "table"}};
  const std::vector<SpecProblem> expected = {
      {"/objects/1/place/wall", "'table' is a table, expected an object of kind wall"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, PlacementKeysDependOnTheRelation) {
  json spec = minimalSpec();
  spec["objects"][0]["place"] = {{"relation", "from_base"}, {"distance", 0.6}, {"support", "x"}};
  const std::vector<SpecProblem> expected = {
      {"/objects/0/place/bearing_deg", "required key is missing"},
      {"/objects/0/place/support",
       "unknown key; allowed: bearing_deg, distance, relation, yaw_deg, z"}};
  EXPECT_EQ(validateSpec(spec), expected) << describe(validateSpec(spec));
}

TEST(SpecValidatorTest, LoadValidSpecThrowsWithPathPointerAndMessage) {
  json spec = minimalSpec();
  spec["objects"][0]["params"]["height"] = "tall";
  const std::string path = writeTemp("invalid.json", spec.dump(2));
  try {
    loadValidSpec(path);
    FAIL() << "expected fmp::Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              path +
                  ": /objects/0/params/height: expected a number in (0, 5] or {\"uniform\": "
                  "...} or {\"normal\": ...} or {\"choice\": ...} or {\"int\": ...}, got \"tall\"");
  }
}

TEST(SchemaValidatorTest, SupportsTheGenericKeywords) {
  const SchemaValidator dut(json::parse(R"({
    "type": "object", "additionalProperties": false,
    "properties": {
      "pair": {"type": "array", "prefixItems": [{"type": "string", "minLength": 1}, {"const": 3}],
               "items": {"type": "boolean"}, "maxItems": 3},
      "n": {"type": "integer", "exclusiveMinimum": 0, "exclusiveMaximum": 10},
      "s": {"anyOf": [{"type": "string", "pattern": "^a"}, {"type": "null"}]},
      "x": {"$ref": "#/$defs/x"}
    },
    "$defs": {"x": {"if": {"type": "number"}, "then": {"minimum": 1}, "else": {"type": "string"}}}
  })"));
  const json doc = json::parse(R"({"pair": ["", 4, true, 1], "n": 10, "s": "b", "x": 0.5})");
  const std::vector<SpecProblem> expected = {{"/n", "expected an integer in (0, 10), got 10"},
                                             {"/pair", "expected at most 3 items, got 4"},
                                             {"/pair/0", "expected a non-empty string"},
                                             {"/pair/1", "expected 3, got 4"},
                                             {"/pair/3", "expected a boolean, got 1"},
                                             {"/s", "expected a string matching ^a, got \"b\""},
                                             {"/x", "expected a number >= 1, got 0.5"}};
  EXPECT_EQ(dut.validate(doc), expected) << describe(dut.validate(doc));
  EXPECT_TRUE(
      dut.validate(json::parse(R"({"pair": ["a", 3], "n": 1, "s": null, "x": "ok"})")).empty());
}

TEST(SchemaValidatorTest, RejectsUnsupportedSchemas) {
  EXPECT_THROW(SchemaValidator(json::parse(R"({"type": "string", "format": "email"})")), Error);
  EXPECT_THROW(SchemaValidator(json::parse(R"({"$ref": "#/$defs/missing"})")), Error);
  EXPECT_THROW(SchemaValidator(json::parse(R"({"pattern": "("})")), Error);
}

TEST(SpecVocabularyTest, KindsMatchTheSchemaAndTheSurfaceTable) {
  const json& schema = SchemaValidator::specSchema().schema();
  const json& kinds = schema["$defs"]["object"]["properties"]["kind"]["enum"];
  EXPECT_EQ(kinds.size(), 12u);
  const std::string vocabulary = specVocabulary();
  for (const json& kind : kinds) {
    const std::string k = kind.get<std::string>();
    EXPECT_TRUE(schema["$defs"].contains("params_" + k)) << k;
    EXPECT_NE(vocabulary.find("- `" + k + "`: "), std::string::npos) << k;
  }
  EXPECT_EQ(surfacesOfKind("shelf"), (std::vector<std::string>{"top", "level"}));
  EXPECT_EQ(surfacesOfKind("dresser"), (std::vector<std::string>{"top", "floor"}));
  EXPECT_TRUE(surfacesOfKind("cylinder").empty());
}

TEST(SpecVocabularyTest, TheKindTableIsTheSchemasVocabulary) {
  // Every kind of the schema's enum is one KindInfo, in the same order; its params_<kind> entry
  // has the same parameter names, the same required ones and the same defaults.
  const json& defs = SchemaValidator::specSchema().schema()["$defs"];
  const json& kinds = defs["object"]["properties"]["kind"]["enum"];
  ASSERT_EQ(kinds.size(), kindTable().size());
  for (size_t i = 0; i < kinds.size(); ++i) {
    const KindInfo& info = kindTable()[i];
    EXPECT_EQ(kinds[i].get<std::string>(), info.name);
    EXPECT_EQ(findKind(info.name), &info);
    const json& params = defs["params_" + info.name];
    std::set<std::string> in_schema, required_in_schema, in_table, required_in_table;
    for (const auto& [name, property] : params["properties"].items()) {
      in_schema.insert(name);
      if (!info.params.count(name)) continue;
      const double d = info.params.at(name);
      if (std::isnan(d)) {
        EXPECT_FALSE(property.contains("default")) << info.name << "." << name;
      } else {
        ASSERT_TRUE(property.contains("default")) << info.name << "." << name;
        EXPECT_EQ(property["default"].get<double>(), d) << info.name << "." << name;
      }
    }
    for (const json& name : params.value("required", json::array()))
      required_in_schema.insert(name.get<std::string>());
    for (const auto& [name, d] : info.params) {
      in_table.insert(name);
      if (std::isnan(d)) required_in_table.insert(name);
    }
    EXPECT_EQ(in_table, in_schema) << info.name;
    EXPECT_EQ(required_in_table, required_in_schema) << info.name;
    // The table's own fields name parameters the kind has.
    for (const std::string& p : {info.top_needs, info.level_param, info.per_row_param})
      if (!p.empty()) EXPECT_TRUE(info.params.count(p)) << info.name << ": " << p;
    const bool has_levels = std::count(info.surfaces.begin(), info.surfaces.end(), "level") > 0;
    EXPECT_EQ(has_levels, !info.level_param.empty()) << info.name;
    EXPECT_TRUE(info.build) << info.name;
  }
  EXPECT_EQ(findKind("sofa"), nullptr);
}

TEST(SpecPromptTest, FillsEveryPlaceholderAndRefusesHeldOutExamples) {
  PromptInputs inputs;
  inputs.robot_name = "arm";
  inputs.reach = {0.96, -0.79, 1.12};
  inputs.hint = "a kitchen counter";
  inputs.examples = {kSource + "/scenes/specs/bins_pair.json"};
  const std::string dut = renderSpecPrompt(
      "{{robot_name}} {{reach_m}} {{z_range_m}} {{target_r_max_m}} {{target_z_min_m}} "
      "{{target_z_max_m}} {{hint}}\n"
      "{{example_1}}",
      "t.md", inputs);
  EXPECT_EQ(dut.substr(0, dut.find('\n')),
            "arm 0.96 -0.79 to 1.12 0.80 -0.20 0.90 a kitchen counter");
  EXPECT_NE(dut.find("Example 1 (family `bins_pair`)"), std::string::npos);
  EXPECT_THROW(renderSpecPrompt("{{nope}}", "t.md", inputs), Error);
  EXPECT_THROW(renderSpecPrompt("{{example_2}}", "t.md", inputs), Error);
  inputs.examples = {kSource + "/scenes/heldout/shelf1.json"};
  EXPECT_THROW(renderSpecPrompt("{{examples}}", "t.md", inputs), Error);
}

TEST(SpecPromptTest, ShippedTemplateRenders) {
  std::ifstream in(defaultPromptTemplatePath());
  ASSERT_TRUE(in) << defaultPromptTemplatePath();
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  PromptInputs inputs;
  inputs.robot_name = "ur5e";
  inputs.reach = {0.96, -0.79, 1.12};
  inputs.examples = defaultPromptExamples();
  const std::string dut = renderSpecPrompt(text, defaultPromptTemplatePath(), inputs);
  EXPECT_EQ(dut.find("{{"), std::string::npos);
  EXPECT_NE(dut.find("\"$defs\""), std::string::npos);  // the schema is shown
  EXPECT_NE(dut.find("Example 2"), std::string::npos);
}

TEST(RobotReachTest, Ur5eReachIsDeterministicAndPlausible) {
  const RobotModel robot = RobotModel::fromUrdfFile(kSource + "/robots/ur5e/ur5e.urdf");
  const RobotReach a = estimateReach(robot, 5000, 7);
  const RobotReach b = estimateReach(robot, 5000, 7);
  EXPECT_EQ(a.horizontal_m, b.horizontal_m);
  EXPECT_EQ(a.z_min_m, b.z_min_m);
  // UR5e: 0.425 + 0.392 m links plus the wrist; nominal reach 0.85 m from the shoulder.
  EXPECT_GT(a.horizontal_m, 0.8);
  EXPECT_LT(a.horizontal_m, 1.05);
  EXPECT_LT(a.z_min_m, -0.6);
  EXPECT_GT(a.z_max_m, 0.9);
  EXPECT_THROW(estimateReach(robot, 0), Error);
}

}  // namespace
}  // namespace fmp::generator
