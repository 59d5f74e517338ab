// fmp::policy — stage entry point (filled in by the policy issue).
#pragma once

namespace fmp::policy {

/// The stage's name, so the CLI can list which stages are built in.
const char* stageName();

}  // namespace fmp::policy
