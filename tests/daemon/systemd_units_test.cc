// Static checks of the systemd units and of the installed layout.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "daemon/config.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

fs::path BinaryDir() {
  const char* dir = std::getenv("EDGECARVE_BINARY_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(EDGECARVE_TEST_BINARY_DIR);
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// "Overall exposure level for X: 2.1 OK" -> 2.1 (or -1).
double ExposureOf(const fs::path& service) {
  std::string output;
  RunCommand("systemd-analyze security --offline=yes --no-pager '" + service.string() + "'",
             &output);
  std::smatch match;
  if (!std::regex_search(output, match,
                         std::regex("Overall exposure level for [^:]+: ([0-9.]+)"))) {
    ADD_FAILURE() << output;
    return -1.0;
  }
  return std::stod(match[1]);
}

TEST(SystemdUnitsTest, VerifyPrintsNothingForTheBuiltUnits) {
  const fs::path units = BinaryDir() / "systemd" / "build";
  ASSERT_TRUE(fs::exists(units / "edgecarved.service"));
  ASSERT_TRUE(fs::exists(BinaryDir() / "bin" / "edgecarved")) << "build edgecarved first";
  std::string output;
  const int rc = RunCommand("cd '" + units.string() +
                                "' && systemd-analyze verify --man=no edgecarved.socket "
                                "edgecarved.service",
                            &output);
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(output, "");
}

TEST(SystemdUnitsTest, ExposureIsAtMost2Point5) {
  const double exposure = ExposureOf(BinaryDir() / "systemd" / "build" / "edgecarved.service");
  EXPECT_GT(exposure, 0.0);
  EXPECT_LE(exposure, 2.5);
  // The same gate as CI would use: threshold 25 on the 0-100 scale.
  EXPECT_EQ(RunCommand("systemd-analyze security --offline=yes --threshold=25 '" +
                       (BinaryDir() / "systemd" / "build" / "edgecarved.service").string() +
                       "' >/dev/null"),
            0);
}

TEST(SystemdUnitsTest, UnitHasTheLifecycleSettings) {
  const std::string unit = ReadText(BinaryDir() / "systemd" / "build" / "edgecarved.service");
  for (const char* line : {"Type=notify", "WatchdogSec=", "Restart=on-failure",
                           "StateDirectory=edgecarve", "DynamicUser=yes", "NotifyAccess=main"}) {
    EXPECT_NE(unit.find(line), std::string::npos) << line;
  }
  const std::string socket = ReadText(BinaryDir() / "systemd" / "build" / "edgecarved.socket");
  EXPECT_NE(socket.find("SocketMode=0660"), std::string::npos);
}

TEST(SystemdUnitsTest, InstallIntoAStagingRootPutsEverythingInPlace) {
  testing::TempDir stage;
  std::string output;
  ASSERT_EQ(RunCommand("DESTDIR='" + stage.path().string() + "' cmake --install '" +
                           BinaryDir().string() + "' --component daemon",
                       &output),
            0)
      << output;
  // The prefix is whatever the build was configured with; find it from the binary.
  fs::path sbin;
  for (const auto& entry : fs::recursive_directory_iterator(stage.path())) {
    if (entry.path().filename() == "edgecarved" &&
        entry.path().parent_path().filename() == "sbin") {
      sbin = entry.path();
    }
  }
  ASSERT_FALSE(sbin.empty()) << output;
  const fs::path prefix = sbin.parent_path().parent_path();
  EXPECT_TRUE(fs::exists(prefix / "bin" / "edgecarvectl"));
  // Units go to <prefix>/lib/systemd/system, or wherever EDGECARVE_SYSTEMD_UNIT_DIR says
  // (the Debian package: /lib/systemd/system).
  fs::path service;
  for (const auto& entry : fs::recursive_directory_iterator(stage.path())) {
    if (entry.path().filename() == "edgecarved.service") service = entry.path();
  }
  ASSERT_FALSE(service.empty()) << output;
  const fs::path socket = service.parent_path() / "edgecarved.socket";
  ASSERT_TRUE(fs::exists(service));
  ASSERT_TRUE(fs::exists(socket));
  EXPECT_TRUE(fs::exists(prefix / "lib" / "sysusers.d" / "edgecarve.conf"));
  EXPECT_TRUE(fs::exists(prefix / "share" / "bash-completion" / "completions" / "edgecarvectl"));
#ifdef EDGECARVE_MAN_ENABLED
  for (const char* page : {"man8/edgecarved.8", "man1/edgecarvectl.1", "man5/edgecarved.yaml.5"}) {
    EXPECT_TRUE(fs::exists(prefix / "share" / "man" / page)) << page;
  }
#endif
  const fs::path config = stage / "etc" / "edgecarve" / "edgecarved.yaml";
  ASSERT_TRUE(fs::exists(config));
  EXPECT_NO_THROW(LoadConfigFile(config));

  // The installed unit starts the installed binary with the installed config.
  const std::string unit = ReadText(service);
  const std::string installed_binary =
      "/" + fs::relative(sbin, stage.path()).string();  // path on the target system
  EXPECT_NE(unit.find("ExecStart=" + installed_binary + " --config /etc/edgecarve/edgecarved.yaml"),
            std::string::npos)
      << unit;
  // Verify the staged units as they are, with only ExecStart pointed into the stage.
  testing::TempDir check;
  std::string staged = unit;
  staged.replace(staged.find("ExecStart=" + installed_binary),
                 std::string("ExecStart=" + installed_binary).size(), "ExecStart=" + sbin.string());
  std::ofstream(check / "edgecarved.service") << staged;
  fs::copy_file(socket, check / "edgecarved.socket");
  output.clear();
  EXPECT_EQ(RunCommand("cd '" + check.path().string() +
                           "' && systemd-analyze verify --man=no edgecarved.socket "
                           "edgecarved.service",
                       &output),
            0);
  EXPECT_EQ(output, "");
  EXPECT_LE(ExposureOf(check / "edgecarved.service"), 2.5);
  // The staged binary runs.
  output.clear();
  EXPECT_EQ(RunCommand("'" + sbin.string() + "' --check-config '" + config.string() + "'", &output),
            0)
      << output;
}

}  // namespace
}  // namespace edgecarve
