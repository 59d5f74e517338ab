// Explicit, reproducible seeding: every random stream derives from (global seed, ids...).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <random>

namespace fmp {

/// The generator every stage passes explicitly; never seeded from the clock.
using Rng = std::mt19937_64;

/// SplitMix64 finaliser: a well-mixed 64-bit hash of one value.
inline uint64_t mixSeed(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Seed for a sub-stream, e.g. deriveSeed(run_seed, {scene_id, problem_id}). Order matters.
inline uint64_t deriveSeed(uint64_t global, std::initializer_list<uint64_t> ids) {
  uint64_t s = mixSeed(global);
  for (uint64_t id : ids) s = mixSeed(s ^ mixSeed(id + 0x632BE59BD9B4E019ULL));
  return s;
}

/// Uniform double in [0, 1) from 53 random bits (identical on every platform, unlike
/// std::uniform_real_distribution).
inline double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace fmp
