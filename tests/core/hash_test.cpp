// The one hash spelling: known FNV-1a values, the prefix, and reading the bare form of old rows.
#include "fmp/core/hash.h"

#include <gtest/gtest.h>

namespace fmp {
namespace {

TEST(ContentHash, IsTheFnv1a64OfTheBytesWithItsAlgorithmNamed) {
  // Published FNV-1a 64 test vectors.
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(contentHash(""), "fnv1a64:cbf29ce484222325");
  EXPECT_EQ(contentHash("foobar"), "fnv1a64:85944171f73967e8");
  // Leading zeros are kept: always 16 digits.
  for (const std::string s : {"", "a", "b", "xyz", "0123456789"})
    EXPECT_EQ(contentHash(s).size(), 8u + 16u) << s;
}

TEST(ContentHash, BareDigitsOfOldRowsReadAsTheSameHash) {
  EXPECT_TRUE(isBareHash("85944171f73967e8"));
  EXPECT_EQ(canonicalHash("85944171f73967e8"), contentHash("foobar"));
  EXPECT_EQ(canonicalHash(contentHash("foobar")), contentHash("foobar"));
  // Anything else is not taken for an old fnv1a64 hash.
  for (const std::string s : {"unknown", "none", "", "sha256:00", "85944171F73967E8",
                              "85944171f73967e", "85944171f73967e8a", "fnv1a64:spec-a"}) {
    EXPECT_FALSE(isBareHash(s)) << s;
    EXPECT_EQ(canonicalHash(s), s);
  }
}

TEST(ContentHash, DigitsAreTheSameForBothSpellings) {
  EXPECT_EQ(hashDigits(contentHash("foobar")), "85944171f73967e8");
  EXPECT_EQ(hashDigits("85944171f73967e8"), "85944171f73967e8");
  EXPECT_EQ(hashDigits("sha256:00"), "sha256:00");
}

}  // namespace
}  // namespace fmp
