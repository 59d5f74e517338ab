// What the fuzz harnesses share: the input as a file (for readers that take a path), and the
// one exception type a bad input may end in.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

namespace fmp::fuzz {

/// The input's bytes in a file of this process (`suffix` gives readers the extension they
/// expect); rewritten for every input, removed at exit.
inline const std::string& inputFile(const uint8_t* data, size_t size, const std::string& suffix) {
  static const std::string path = "/tmp/fmp-fuzz-" + std::to_string(::getpid()) + suffix;
  static const struct Remove {
    ~Remove() { std::remove(path.c_str()); }
  } remove_at_exit;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

inline std::string text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace fmp::fuzz
