// The parts of debian/ that can drift from the build, checked without
// building the package (which CI does not do: docs/PACKAGING.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = EDGECARVE_SOURCE_DIR;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(PackagingTest, ChangelogVersionIsTheProjectVersion) {
  const std::string changelog = ReadText(kSource / "debian" / "changelog");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(changelog, m, std::regex(R"(^edgecarve \(([^)]+)\) )")))
      << changelog.substr(0, 200);
  // A native package: the Debian version is the upstream version.
  EXPECT_EQ(m[1].str(), EDGECARVE_PROJECT_VERSION);
}

// Every path the package's .install files name is installed by
// `cmake --install` (with the package's prefix), so dh_install finds it; and
// everything installed is named by one of them, so dh_missing passes.
TEST(PackagingTest, InstallFilesNameExactlyWhatCmakeInstalls) {
#ifndef EDGECARVE_MAN_ENABLED
  GTEST_SKIP() << "configured with EDGECARVE_MAN_ENABLED=OFF: no manual pages to install";
#endif
  testing::TempDir stage;
  std::string output;
  ASSERT_EQ(testing::RunCommand("DESTDIR='" + stage.path().string() + "' cmake --install '" +
                                    EDGECARVE_TEST_BINARY_DIR + "' --prefix /usr",
                                &output),
            0)
      << output;
  std::set<std::string> installed;
  for (const auto& entry : fs::recursive_directory_iterator(stage.path())) {
    if (entry.is_directory()) continue;
    std::string path = fs::relative(entry.path(), stage.path()).string();
    // The package installs units to /lib/systemd/system (debian/rules), the
    // default build under the prefix.
    if (path.rfind("usr/lib/systemd/system/", 0) == 0) path = path.substr(4);
    installed.insert(path);
  }
  std::set<std::string> named;
  for (const char* file : {"edgecarve.install", "edgecarve-tools.install"}) {
    std::istringstream lines(ReadText(kSource / "debian" / file));
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty() && line[0] != '#') named.insert(line);
    }
  }
  for (const std::string& path : named) {
    EXPECT_EQ(installed.count(path), 1U)
        << "debian/*.install names " << path << ", which cmake --install does not install";
  }
  for (const std::string& path : installed) {
    EXPECT_EQ(named.count(path), 1U) << "cmake --install installs " << path
                                     << ", which no debian/*.install names (dh_missing fails)";
  }
}

}  // namespace
}  // namespace edgecarve
