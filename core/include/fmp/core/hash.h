// Content hashes for provenance (spec, URDF, suite identity); not for security.
#pragma once

#include <cstdint>
#include <string>

namespace fmp {

/// 64-bit FNV-1a of the bytes, as 16 lowercase hex digits.
std::string contentHash(const std::string& bytes);

}  // namespace fmp
