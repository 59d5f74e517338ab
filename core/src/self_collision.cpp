// Self-collision pair classification by random sampling.
#include "fmp/core/self_collision.h"

#include <map>

#include "fmp/core/collision_world.h"
#include "fmp/core/rng.h"

namespace fmp {

SelfCollisionReport computeDisabledPairs(const RobotModel& model,
                                         const SelfCollisionSettings& settings) {
  RobotModel plain = model;
  plain.setDisabledPairs({});  // adjacent pairs only
  CollisionWorld world(plain);
  SelfCollisionReport report;
  for (const DisabledPair& p : plain.disabledPairs()) report.adjacent.push_back(p);

  std::vector<std::pair<int, int>> candidates;
  const std::vector<int>& bodies = plain.bodies();
  for (size_t a = 0; a < bodies.size(); ++a) {
    for (size_t b = a + 1; b < bodies.size(); ++b) {
      if (!plain.collisionDisabled(bodies[a], bodies[b]))
        candidates.emplace_back(bodies[a], bodies[b]);
    }
  }
  auto name = [&](int link) { return plain.links()[static_cast<size_t>(link)].name; };
  std::map<std::pair<int, int>, std::string> decided;
  for (const auto& pair : world.selfCollidingPairs(plain.neutralConfiguration(), true)) {
    decided[pair] = "default";
  }
  std::map<std::pair<int, int>, int> hits;
  Rng rng(settings.seed);
  for (int s = 0; s < settings.samples; ++s) {
    const Eigen::VectorXd q = plain.randomConfiguration(rng);
    for (const auto& pair : world.selfCollidingPairs(q, true)) ++hits[pair];
  }
  report.samples = settings.samples;
  for (const auto& pair : candidates) {
    if (decided.count(pair)) continue;
    const int count = hits.count(pair) ? hits[pair] : 0;
    if (count == 0)
      decided[pair] = "never";
    else if (count >= settings.always_fraction * settings.samples)
      decided[pair] = "always";
  }
  for (const auto& pair : candidates) {
    auto it = decided.find(pair);
    if (it == decided.end()) {
      ++report.enabled_pairs;
    } else {
      report.disabled.push_back({name(pair.first), name(pair.second), it->second});
    }
  }
  return report;
}

}  // namespace fmp
