// fmp::generator — placeholder translation unit so the target compiles and links.
#include "fmp/generator/generator.h"

namespace fmp::generator {

const char* stageName() { return "generator"; }

}  // namespace fmp::generator
