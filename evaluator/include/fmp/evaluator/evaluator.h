// fmp::evaluator — stage entry point (filled in by the evaluator issue).
#pragma once

namespace fmp::evaluator {

/// The stage's name, so the CLI can list which stages are built in.
const char* stageName();

}  // namespace fmp::evaluator
