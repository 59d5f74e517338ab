// libFuzzer harness: a scene spec (JSON text) through the validator and, when it passes, the
// parser the generator uses. Bad specs must end in problems or fmp::Error, nothing else.
#include <nlohmann/json.hpp>

#include "fmp/core/error.h"
#include "fmp/generator/spec.h"
#include "fmp/generator/spec_validator.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json spec =
      nlohmann::json::parse(fmp::fuzz::text(data, size), nullptr, /*allow_exceptions=*/false);
  if (spec.is_discarded()) return 0;
  try {
    const std::vector<fmp::generator::SpecProblem> problems = fmp::generator::validateSpec(spec);
    for (const fmp::generator::SpecProblem& p : problems)
      (void)fmp::generator::formatProblem("fuzz.json", p);
    if (problems.empty()) (void)fmp::generator::parseSpec(spec, "fuzz.json");
  } catch (const fmp::Error&) {
  }
  return 0;
}
