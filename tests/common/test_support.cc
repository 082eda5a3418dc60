#include "tests/common/test_support.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace edgecarve::testing {
namespace fs = std::filesystem;

TempDir::TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "nogtest";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  std::string pattern = (fs::temp_directory_path() / ("edgecarve-" + name + "-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("mkdtemp failed for " + pattern);
  }
  path_ = pattern;
}

TempDir::~TempDir() {
  if (std::getenv("EDGECARVE_KEEP_TEST_DIRS") != nullptr) return;
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

fs::path DataRoot() {
  if (const char* env = std::getenv("EDGECARVE_DATA_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return EDGECARVE_DEFAULT_DATA_DIR;
}

std::optional<fs::path> KittiSampleDrive() {
  const fs::path drive =
      DataRoot() / "kitti-raw-0009" / "2011_09_26" / "2011_09_26_drive_0009_sync";
  if (!fs::is_directory(drive / "image_00" / "data")) return std::nullopt;
  return drive;
}

fs::path BuiltProgram(const std::string& name) {
  const char* binary_dir = std::getenv("EDGECARVE_BINARY_DIR");
  const fs::path root =
      binary_dir != nullptr ? fs::path(binary_dir) : fs::path(EDGECARVE_BINARY_DIR);
  return root / "bin" / name;
}

int RunCommand(const std::string& command, std::string* output) {
  const std::string full = command + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    if (output != nullptr) output->append(buffer.data(), n);
  }
  const int status = pclose(pipe);
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

}  // namespace edgecarve::testing
