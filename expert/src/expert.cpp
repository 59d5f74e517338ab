// fmp::expert — placeholder translation unit so the target compiles and links.
#include "fmp/expert/expert.h"

namespace fmp::expert {

const char* stageName() { return "expert"; }

}  // namespace fmp::expert
