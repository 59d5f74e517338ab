// The code version recorded with every row a run writes.
#pragma once

namespace fmp {

/// "<project version>+<git describe --always --dirty>", fixed at build time.
const char* codeVersion();

}  // namespace fmp
