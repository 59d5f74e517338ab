// The sampling pass (as in MoveIt's setup assistant) that finds self-collision pairs to skip.
#pragma once

#include <cstdint>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp {

struct SelfCollisionSettings {
  int samples{20000};            ///< random configurations within the joint limits
  uint64_t seed{1};              ///< sampling is deterministic given the seed
  double always_fraction{0.95};  ///< pairs in contact in at least this share: "always"
};

struct SelfCollisionReport {
  std::vector<DisabledPair> disabled;  ///< "default", "always" and "never" pairs (not adjacent)
  std::vector<DisabledPair> adjacent;  ///< adjacent pairs (never checked)
  int enabled_pairs{0};                ///< body pairs that stay checked
  int samples{0};
};

/// Samples configurations and classifies every non-adjacent body pair: in contact at the
/// neutral configuration ("default"), in contact almost always ("always"), never in contact
/// ("never"). The rest stay enabled. The model's current disabled list is ignored.
SelfCollisionReport computeDisabledPairs(const RobotModel& model,
                                         const SelfCollisionSettings& settings = {});

}  // namespace fmp
