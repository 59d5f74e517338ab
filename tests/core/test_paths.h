// Paths and scratch directories shared by the core tests.
#pragma once

#include <filesystem>
#include <random>
#include <string>

namespace fmp::test {

inline std::string ur5eUrdf() { return std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf"; }
inline std::string robotFixture(const std::string& name) {
  return std::string(FMP_TEST_DATA_DIR) + "/robots/" + name;
}

/// A fresh directory under the system temp dir, removed when the object dies.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("fmp_test_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace fmp::test
