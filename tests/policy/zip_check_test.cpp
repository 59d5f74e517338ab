// The model file's zip check (Torch-free): whole archives pass; damaged ones are refused naming
// the entry, before Torch (whose parsers crashed on some) reads them.
#include "zip_check.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "common/fixtures.h"

namespace fmp::policy {
namespace {

using fmp::test::errorMessage;
using fmp::test::hasSubstr;

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kSource = FMP_SOURCE_DIR;

TEST(ZipCheck, TheShippedModelPasses) {
  const std::string bytes = readFile(kSource + "/models/ur5e-fmp.pt");
  ASSERT_GT(bytes.size(), 1000000u);
  EXPECT_EQ(errorMessage([&] { checkZipArchive(bytes, "ur5e-fmp.pt"); }), "<no fmp::Error>");
}

TEST(ZipCheck, TheArchivesThatCrashedTorchAreRefusedByTheirCrc) {
  // LibTorch 1.13's TorchScript type parser segfaulted on this one (fuzz/known/model/).
  EXPECT_EQ(errorMessage([&] {
              checkZipArchive(
                  readFile(kSource + "/fuzz/known/model/libtorch_parse_class_constant_segv.pt"),
                  "segv.pt");
            }),
            "segv.pt: not a model file written by `fmp train`, or a damaged one (entry "
            "'tiny.pt/data/23': CRC-32 0xe2aaee6d where "
            "the archive says 0xdb658d25)");
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          checkZipArchive(
                              readFile(kSource + "/fuzz/regressions/model/jit_error_report.pt"),
                              "jit.pt");
                        }),
                        "jit.pt: not a model file written by `fmp train`, or a damaged one (entry "
                        "'tiny.pt/data/19': CRC-32"));
  // Re-zipped with valid CRCs, the same content passes (Torch then refuses it, policy_test).
  EXPECT_EQ(errorMessage([&] {
              checkZipArchive(
                  readFile(kSource + "/fuzz/regressions/model/jit_error_report_valid_crc.pt"),
                  "jit.pt");
            }),
            "<no fmp::Error>");
}

TEST(ZipCheck, DamageAnywhereIsNamed) {
  const std::string good = readFile(kSource + "/models/ur5e-fmp.pt");
  auto refused = [&](std::string bytes) {
    return errorMessage([&] { checkZipArchive(bytes, "m.pt"); });
  };
  // One flipped bit in the first tensor's data (a stored entry).
  std::string flipped = good;
  flipped[good.find("data/0") + 200] ^= 0x01;
  EXPECT_TRUE(hasSubstr(refused(flipped),
                        "m.pt: not a model file written by `fmp train`, or a damaged one (entry '"))
      << refused(flipped);
  EXPECT_TRUE(hasSubstr(refused(flipped), "': CRC-32 0x"));
  // Cut short: the end record is gone.
  EXPECT_EQ(refused(good.substr(0, good.size() / 2)),
            "m.pt: not a model file written by `fmp train`, or a damaged one (no zip "
            "end-of-central-directory record)");
  EXPECT_EQ(refused("not a model"),
            "m.pt: not a model file written by `fmp train`, or a damaged one (too short for a zip "
            "archive)");
  EXPECT_EQ(refused(std::string(100, '\0')),
            "m.pt: not a model file written by `fmp train`, or a damaged one (no zip "
            "end-of-central-directory record)");
  // The central directory's offset pointing past the end.
  std::string moved = good;
  const size_t end = good.rfind(std::string("PK\x05\x06", 4));
  ASSERT_NE(end, std::string::npos);
  moved[end + 19] = '\x7f';
  EXPECT_EQ(refused(moved),
            "m.pt: not a model file written by `fmp train`, or a damaged one (the central "
            "directory lies outside the file)");
  // A damaged deflated entry: every byte of its data zeroed.
  std::string deflated = good;
  bool found = false;
  for (size_t at = deflated.find(std::string("PK\x03\x04", 4)); at != std::string::npos;
       at = deflated.find(std::string("PK\x03\x04", 4), at + 4)) {
    if (deflated[at + 8] != 8) continue;  // compression method: deflate
    const auto u16 = [&](size_t i) {
      return static_cast<size_t>(static_cast<unsigned char>(deflated[i])) |
             static_cast<size_t>(static_cast<unsigned char>(deflated[i + 1])) << 8;
    };
    const size_t data = at + 30 + u16(at + 26) + u16(at + 28);
    for (size_t i = 0; i < 8; ++i) deflated[data + i] = '\xff';
    found = true;
    break;
  }
  ASSERT_TRUE(found);
  EXPECT_TRUE(
      hasSubstr(refused(deflated),
                "m.pt: not a model file written by `fmp train`, or a damaged one (entry '"));
}

}  // namespace
}  // namespace fmp::policy
