// fmp::expert — stage entry point (filled in by the expert issue).
#pragma once

namespace fmp::expert {

/// The stage's name, so the CLI can list which stages are built in.
const char* stageName();

}  // namespace fmp::expert
