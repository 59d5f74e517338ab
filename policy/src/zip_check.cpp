// Zip integrity: end of central directory (zip64 too), central entries, local headers, CRC-32
// of stored and deflated data (zlib).
#include "zip_check.h"

#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <vector>

#include "fmp/core/error.h"

namespace fmp::policy {
namespace {

constexpr uint32_t kEndOfCentralDirectory = 0x06054b50;
constexpr uint32_t kZip64Locator = 0x07064b50;
constexpr uint32_t kZip64End = 0x06064b50;
constexpr uint32_t kCentralEntry = 0x02014b50;
constexpr uint32_t kLocalEntry = 0x04034b50;

/// Little-endian reads with bounds, each failure a message naming what was being read.
class Reader {
 public:
  Reader(const std::string& bytes, const std::string& what) : b_(bytes), what_(what) {}

  uint64_t size() const { return b_.size(); }
  bool fits(uint64_t at, uint64_t n) const { return at <= b_.size() && n <= b_.size() - at; }
  uint64_t le(uint64_t at, int n, const char* field) const {
    if (!fits(at, static_cast<uint64_t>(n))) fail(std::string(field) + " lies outside the file");
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b_[at + i]);
    return v;
  }
  const unsigned char* data(uint64_t at) const {
    return reinterpret_cast<const unsigned char*>(b_.data()) + at;
  }
  [[noreturn]] void fail(const std::string& reason) const {
    throw Error(what_ + ": not a model file written by `fmp train`, or a damaged one (" + reason +
                ")");
  }

 private:
  const std::string& b_;
  const std::string& what_;
};

std::string hex(uint64_t v) {
  char s[19];
  std::snprintf(s, sizeof s, "0x%08llx", static_cast<unsigned long long>(v));
  return s;
}

uint32_t crcOf(const unsigned char* data, uint64_t n) {
  uLong crc = crc32(0L, Z_NULL, 0);
  while (n > 0) {
    const auto chunk = static_cast<uInt>(n > (1u << 30) ? (1u << 30) : n);
    crc = crc32(crc, data, chunk);
    data += chunk;
    n -= chunk;
  }
  return static_cast<uint32_t>(crc);
}

/// CRC-32 of the raw-deflate stream's output, which must be exactly `expected_size` bytes.
bool inflatedCrc(const unsigned char* data, uint64_t n, uint64_t expected_size, uint32_t& crc) {
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return false;
  std::vector<unsigned char> out(1 << 16);
  uLong running = crc32(0L, Z_NULL, 0);
  uint64_t produced = 0;
  z.next_in = const_cast<unsigned char*>(data);
  z.avail_in = static_cast<uInt>(n);  // a model entry is far below 4 GiB; larger ones fail size
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = out.data();
    z.avail_out = static_cast<uInt>(out.size());
    rc = inflate(&z, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) break;
    const uint64_t got = out.size() - z.avail_out;
    produced += got;
    if (produced > expected_size) break;
    running = crc32(running, out.data(), static_cast<uInt>(got));
    if (rc == Z_OK && got == 0 && z.avail_in == 0) break;  // truncated stream
  }
  inflateEnd(&z);
  crc = static_cast<uint32_t>(running);
  return rc == Z_STREAM_END && produced == expected_size;
}

}  // namespace

void checkZipArchive(const std::string& bytes, const std::string& what) {
  const Reader r(bytes, what);
  // The end record: the last signature within the final 22 + 65535 bytes.
  if (r.size() < 22) r.fail("too short for a zip archive");
  uint64_t end = r.size() - 22;
  const uint64_t lowest = r.size() > 22 + 65535 ? r.size() - 22 - 65535 : 0;
  while (r.le(end, 4, "end record") != kEndOfCentralDirectory) {
    if (end == lowest) r.fail("no zip end-of-central-directory record");
    --end;
  }
  uint64_t entries = r.le(end + 10, 2, "entry count");
  uint64_t directory_size = r.le(end + 12, 4, "directory size");
  uint64_t directory = r.le(end + 16, 4, "directory offset");
  if (entries == 0xFFFF || directory_size == 0xFFFFFFFF || directory == 0xFFFFFFFF) {
    if (end < 20 || r.le(end - 20, 4, "zip64 locator") != kZip64Locator)
      r.fail("zip64 fields without a zip64 locator");
    const uint64_t record = r.le(end - 20 + 8, 8, "zip64 record offset");
    if (r.le(record, 4, "zip64 end record") != kZip64End) r.fail("no zip64 end record");
    entries = r.le(record + 32, 8, "zip64 entry count");
    directory_size = r.le(record + 40, 8, "zip64 directory size");
    directory = r.le(record + 48, 8, "zip64 directory offset");
  }
  if (!r.fits(directory, directory_size)) r.fail("the central directory lies outside the file");
  if (entries == 0) r.fail("an empty archive");
  uint64_t at = directory;
  for (uint64_t i = 0; i < entries; ++i) {
    if (r.le(at, 4, "central entry") != kCentralEntry)
      r.fail("central entry " + std::to_string(i) + " is damaged");
    const auto method = r.le(at + 10, 2, "compression method");
    const auto crc = static_cast<uint32_t>(r.le(at + 16, 4, "CRC-32"));
    uint64_t packed = r.le(at + 20, 4, "compressed size");
    uint64_t size = r.le(at + 24, 4, "size");
    const uint64_t name_length = r.le(at + 28, 2, "name length");
    const uint64_t extra_length = r.le(at + 30, 2, "extra length");
    const uint64_t comment_length = r.le(at + 32, 2, "comment length");
    uint64_t local = r.le(at + 42, 4, "local header offset");
    if (!r.fits(at + 46, name_length + extra_length + comment_length))
      r.fail("central entry " + std::to_string(i) + " lies outside the file");
    const std::string name(bytes, at + 46, name_length);
    const std::string entry = "entry '" + name + "'";
    // Zip64 sizes and offset, in this order, for each field saturated above.
    for (uint64_t e = at + 46 + name_length; e + 4 <= at + 46 + name_length + extra_length;) {
      const uint64_t id = r.le(e, 2, "extra id"), n = r.le(e + 2, 2, "extra size");
      if (id == 0x0001) {
        uint64_t f = e + 4;
        for (uint64_t* field : {&size, &packed, &local})
          if (*field == 0xFFFFFFFF) {
            *field = r.le(f, 8, "zip64 extra field");
            f += 8;
          }
      }
      e += 4 + n;
    }
    if (r.le(local, 4, "local header") != kLocalEntry) r.fail(entry + " has no local header");
    const uint64_t data =
        local + 30 + r.le(local + 26, 2, "local name length") + r.le(local + 28, 2, "local extra");
    if (!r.fits(data, packed)) r.fail(entry + " lies outside the file");
    uint32_t computed = 0;
    if (method == 0) {
      if (packed != size) r.fail(entry + " is stored with two sizes");
      computed = crcOf(r.data(data), packed);
    } else if (method == 8) {
      if (packed > 0xFFFFFFFFu || !inflatedCrc(r.data(data), packed, size, computed))
        r.fail(entry + ": its deflated data is damaged");
    } else {
      r.fail(entry + " uses compression method " + std::to_string(method) +
             ", not stored or deflate");
    }
    if (computed != crc)
      r.fail(entry + ": CRC-32 " + hex(computed) + " where the archive says " + hex(crc));
    at += 46 + name_length + extra_length + comment_length;
  }
}

}  // namespace fmp::policy
