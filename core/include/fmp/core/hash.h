// Content hashes for provenance (spec, URDF, suite identity); not for security.
#pragma once

#include <cstdint>
#include <string>

namespace fmp {

/// 64-bit FNV-1a of the bytes.
uint64_t fnv1a64(const std::string& bytes);

/// The one spelling of every hash fmp stores or prints: "<algorithm>:<hex>", here
/// "fnv1a64:" and the 16 lowercase hex digits of fnv1a64(bytes).
std::string contentHash(const std::string& bytes);

/// `hash` in contentHash's spelling. Before schema v9 some hashes were stored as the bare 16
/// digits (rows, runs' settings records, model files and checkpoints); those get the prefix.
/// Any other text (already prefixed, another algorithm, "unknown") comes back unchanged.
std::string canonicalHash(const std::string& hash);

/// The hex digits of an fnv1a64 hash, prefixed or bare. A hash that goes into the input of
/// another hash (a suite's problems, an eval run's model) enters by its digits, so the derived
/// hash is the same before and after the prefix was added, and old suites and runs still match.
std::string hashDigits(const std::string& hash);

/// True for exactly 16 lowercase hex digits: a hash written before the prefix.
bool isBareHash(const std::string& text);

}  // namespace fmp
