// Shared test helpers: per-test temporary directories, the location of the
// shared data sample and of built programs.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace edgecarve::testing {

// A fresh empty directory for the running test, removed when the object dies
// unless EDGECARVE_KEEP_TEST_DIRS is set. Named after the test, so parallel
// ctest runs never share one.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Root of the shared data: $EDGECARVE_DATA_DIR, else the build's default
// (../shared/data beside the source tree).
std::filesystem::path DataRoot();

// The KITTI raw drive 2011_09_26_drive_0009_sync, or nullopt when absent.
std::optional<std::filesystem::path> KittiSampleDrive();

// A program built in this tree (<build>/bin), e.g. BuiltProgram("edgecarve-sim").
std::filesystem::path BuiltProgram(const std::string& name);

// Runs a shell command, returns its exit status (or -1), with stdout+stderr
// captured into *output when given.
int RunCommand(const std::string& command, std::string* output = nullptr);

}  // namespace edgecarve::testing

// Skips the current test with a clear message when the KITTI sample is absent.
#define EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_var)                                       \
  const auto drive_var##_optional = ::edgecarve::testing::KittiSampleDrive();           \
  if (!drive_var##_optional) {                                                          \
    GTEST_SKIP() << "KITTI sample not found under " << ::edgecarve::testing::DataRoot() \
                 << " (set EDGECARVE_DATA_DIR to the folder holding kitti-raw-0009)";   \
  }                                                                                     \
  const std::filesystem::path drive_var = *drive_var##_optional
