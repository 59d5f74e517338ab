// fmp::policy — placeholder translation unit so the target compiles and links.
#include "fmp/policy/policy.h"

namespace fmp::policy {

const char* stageName() { return "policy"; }

}  // namespace fmp::policy
