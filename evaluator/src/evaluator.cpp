// fmp::evaluator — placeholder translation unit so the target compiles and links.
#include "fmp/evaluator/evaluator.h"

namespace fmp::evaluator {

const char* stageName() { return "evaluator"; }

}  // namespace fmp::evaluator
