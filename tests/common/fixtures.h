// Shared by every test suite: a per-test scratch directory, fmp::Error's message, a substring
// assertion and fmp's UR5e. Suite-specific rows and scenes live in the suites' own fixtures
// (tests/db/fixtures.h, tests/evaluator/fixtures.h).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <system_error>

#include "fmp/core/error.h"
#include "fmp/core/robot_model.h"

namespace fmp::test {

/// Creates <tmp>/fmp-<suite>-<test>-<pid>-<n>/ and deletes it (recursively) on destruction.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "fmp-";
    name += info != nullptr ? std::string(info->test_suite_name()) + "-" + info->name() : "x";
    name += "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }

  /// Path of `file` inside the directory.
  std::string file(const std::string& file) const { return (path_ / file).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// The message of the fmp::Error that `body` throws, or "<no fmp::Error>" if it throws none.
template <typename Body>
std::string errorMessage(Body&& body) {
  try {
    body();
  } catch (const fmp::Error& e) {
    return e.what();
  }
  return "<no fmp::Error>";
}

/// Passes when `text` contains `part`, printing both otherwise.
inline ::testing::AssertionResult hasSubstr(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

/// fmp's UR5e (robots/ur5e/ur5e.urdf), loaded once.
inline const RobotModel& ur5e() {
  static const RobotModel robot =
      RobotModel::fromUrdfFile(std::string(FMP_SOURCE_DIR) + "/robots/ur5e/ur5e.urdf");
  return robot;
}

}  // namespace fmp::test
