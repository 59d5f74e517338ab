// FNV-1a content hash, in the one "fnv1a64:<hex>" spelling.
#include "fmp/core/hash.h"

#include <cstdio>

namespace fmp {
namespace {

constexpr const char* kPrefix = "fnv1a64:";
constexpr size_t kPrefixLength = 8;

}  // namespace

uint64_t fnv1a64(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string contentHash(const std::string& bytes) {
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(fnv1a64(bytes)));
  return kPrefix + std::string(out);
}

bool isBareHash(const std::string& text) {
  if (text.size() != 16) return false;
  for (char c : text) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

std::string canonicalHash(const std::string& hash) {
  return isBareHash(hash) ? kPrefix + hash : hash;
}

std::string hashDigits(const std::string& hash) {
  return hash.compare(0, kPrefixLength, kPrefix) == 0 ? hash.substr(kPrefixLength) : hash;
}

}  // namespace fmp
