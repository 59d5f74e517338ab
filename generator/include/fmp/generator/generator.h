// fmp::generator — stage entry point (filled in by the generator issue).
#pragma once

namespace fmp::generator {

/// The stage's name, so the CLI can list which stages are built in.
const char* stageName();

}  // namespace fmp::generator
