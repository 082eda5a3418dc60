// Security properties of the real edgecarved: socket mode 0660 and the
// configured group; a path that exists as something else is refused and left
// untouched; no request names a file or makes the daemon write outside its
// state directory; request size and client count are capped; the carving
// caps on points and cells from the configuration are enforced. The unit's
// `systemd-analyze security` exposure (<= 2.5) is checked by
// tests/daemon/systemd_units_test.cc (ExposureIsAtMost2Point5).
#include <grp.h>
#include <signal.h>
#include <sys/stat.h>

#include <map>
#include <set>

#include "tests/reliability/reliability_support.h"

namespace edgecarve {
namespace {

using reliability::kSecond;
using reliability::Number;
using reliability::Query;
using reliability::RawClient;
using testing::BuiltProgram;
using testing::ChildProcess;
namespace fs = std::filesystem;

class SecurityTest : public testing::GeneratedDriveTest<40> {
 protected:
  void SetUp() override {
    GeneratedDriveTest::SetUp();
    if (IsSkipped()) return;
    ASSERT_TRUE(fs::exists(BuiltProgram("edgecarved")));
  }
  // Runs the daemon with its working directory in dir_/cwd, so that a write
  // to a relative path would show there.
  std::unique_ptr<ChildProcess> Start(const std::string& config, const std::string& socket,
                                      const std::string& rate = "realtime") {
    std::ofstream(ConfigPath()) << reliability::DaemonConfig(config);
    fs::create_directories(dir_ / "cwd");
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{
            "/bin/sh", "-c", "cd \"$0\" && exec \"$@\"", (dir_ / "cwd").string(),
            BuiltProgram("edgecarved").string(), "--config", ConfigPath().string(), "--replay",
            drive_->string(), "--state-dir", State().string(), "--socket", socket, "--rate", rate},
        std::vector<std::string>{}, dir_ / "daemon.log");
  }
  static std::set<std::string> FilesUnder(const fs::path& root, const fs::path& except) {
    std::set<std::string> files;
    for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
         ++it) {
      if (it->path() == except) {
        it.disable_recursion_pending();
        continue;
      }
      files.insert(fs::relative(it->path(), root).string());
    }
    return files;
  }
};

void StopDaemon(ChildProcess& daemon) {
  daemon.Signal(SIGTERM);
  const auto rc = daemon.Wait(60 * kSecond);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0) << daemon.Log();
}

TEST_F(SecurityTest, SocketIsMode0660WithTheConfiguredGroup) {
  const group* entry = getgrnam("nogroup");
  if (entry == nullptr) GTEST_SKIP() << "no group 'nogroup' on this machine";
  const gid_t gid = entry->gr_gid;
  auto daemon = Start("server: {socket_group: nogroup}\n", Socket());
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon->Log();
  struct stat info {};
  ASSERT_EQ(lstat(Socket().c_str(), &info), 0);
  EXPECT_TRUE(S_ISSOCK(info.st_mode));
  EXPECT_EQ(info.st_mode & 07777, 0660U);
  EXPECT_EQ(info.st_gid, gid);
  StopDaemon(*daemon);
  EXPECT_FALSE(fs::exists(Socket()));
}

TEST_F(SecurityTest, PathThatExistsAsSomethingElseIsRefusedAndLeftAlone) {
  // A regular file, a directory with content, a symlink to a file elsewhere.
  const fs::path file = dir_ / "file.sock";
  std::ofstream(file) << "precious";
  const fs::path directory = dir_ / "dir.sock";
  fs::create_directories(directory);
  std::ofstream(directory / "inside") << "keep";
  const fs::path target = dir_ / "target.txt";
  std::ofstream(target) << "target";
  const fs::path link = dir_ / "link.sock";
  fs::create_symlink(target, link);
  for (const fs::path& path : {file, directory, link}) {
    auto daemon = Start("", path.string());
    const auto rc = daemon->Wait(60 * kSecond);
    ASSERT_TRUE(rc.has_value()) << path;
    EXPECT_EQ(*rc, 1) << path << ": " << daemon->Log();
    EXPECT_NE(daemon->Log().find(path.string() + ": exists and is not a socket"), std::string::npos)
        << daemon->Log();
  }
  EXPECT_EQ(testing::ReadFile(file), "precious");
  EXPECT_EQ(testing::ReadFile(directory / "inside"), "keep");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(testing::ReadFile(target), "target");
}

TEST_F(SecurityTest, NoRequestNamesAFileOrWritesOutsideTheStateDirectory) {
  auto daemon = Start("snapshots: {period_s: 0.5}\n", Socket());
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon->Log();
  const std::set<std::string> before = FilesUnder(dir_.path(), dir_ / "state");
  RawClient client(Socket());
  ASSERT_TRUE(client.Connected());
  client.Line();
  // Every parameter that could carry a path is refused; requests without
  // parameters are the only way to make the daemon write (snapshots).
  for (const char* request :
       {"?SNAPSHOT={\"path\":\"/tmp/evil.ply\"};", "?MESH={\"path\":\"../../evil.ply\"};",
        "?MESH={\"file\":\"/etc/passwd\"};", "?MESH={\"output\":\"x.ply\"};",
        "?WATCH={\"enable\":true,\"log\":\"/tmp/x\"};", "?STATUS={\"path\":\"/tmp/x\"};",
        "?CONFIG={\"state_dir\":\"/tmp\"};", "?LOAD={\"path\":\"/etc/shadow\"};",
        "?../../etc/passwd;", "?STATS={\"dump\":\"/tmp/stats\"};"}) {
    const nlohmann::json reply = client.Ask(std::string(request) + "\n");
    EXPECT_EQ(reliability::Text(reply, "class"), "ERROR") << request << " -> " << reply.dump();
  }
  // Legitimate writes: snapshots, all inside the state directory.
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(reliability::Text(client.Ask("?SNAPSHOT;\n"), "class"), "SNAPSHOT_REQUEST");
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  StopDaemon(*daemon);
  std::set<std::string> after = FilesUnder(dir_.path(), dir_ / "state");
  after.erase("q.sock");  // removed at exit, but tolerate its absence or presence
  std::set<std::string> expected = before;
  expected.erase("q.sock");
  EXPECT_EQ(after, expected) << "the daemon created files outside its state directory";
  EXPECT_TRUE(fs::is_empty(dir_ / "cwd"));
  EXPECT_FALSE(fs::exists("/tmp/evil.ply"));
  // And inside it only its own kinds of files.
  for (const auto& entry : fs::recursive_directory_iterator(dir_ / "state")) {
    const std::string name = entry.path().filename().string();
    // Frozen surface: tiles/<X>_<Y>/m<map>-r<run>-c<chunk>.ply (docs/DAEMON.md).
    const fs::path parent = entry.path().parent_path();
    const bool tile_dir = parent.filename() == "tiles" && entry.is_directory();
    const bool piece = parent.parent_path().filename() == "tiles" && name.rfind("m", 0) == 0;
    const bool known = name.rfind("mesh-", 0) == 0 || name == "latest.ply" ||
                       name == "points.ply" || name == "journal" || name == "tiles" || tile_dir ||
                       piece;
    EXPECT_TRUE(known) << entry.path();
  }
}

TEST_F(SecurityTest, RequestSizeAndClientCountAreCappedFromTheConfiguration) {
  auto daemon = Start("server: {max_clients: 64, max_request_bytes: 256}\n", Socket());
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon->Log();
  RawClient first(Socket());
  ASSERT_TRUE(first.Connected());
  first.Line();
  const nlohmann::json refused = first.Ask("?STATUS" + std::string(300, ' ') + ";\n");
  EXPECT_EQ(reliability::Text(refused, "class"), "ERROR");
  EXPECT_NE(reliability::Text(refused, "message").find("longer than 256 bytes"), std::string::npos)
      << refused.dump();
  EXPECT_EQ(reliability::Text(first.Ask("?STATUS;\n"), "class"), "STATUS");  // still usable
  // 63 more fill the 64 slots; the 65th gets an ERROR and is closed.
  std::vector<std::unique_ptr<RawClient>> clients;
  for (int i = 0; i < 63; ++i) {
    clients.push_back(std::make_unique<RawClient>(Socket()));
    ASSERT_NE(clients.back()->Line().find("VERSION"), std::string::npos) << i;
  }
  RawClient extra(Socket());
  const std::string line = extra.Line();
  EXPECT_NE(line.find("too many clients (limit 64)"), std::string::npos) << line;
  EXPECT_TRUE(extra.Line().empty());  // closed
  clients.clear();
  first.Line();  // nothing pending; keeps `first` alive until here
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(reliability::Text(Query(Socket(), "?VERSION;\n"), "class"), "VERSION");  // slots freed
  StopDaemon(*daemon);
}

// Runs the drive at --rate max to its end and returns the final STATS.
nlohmann::json StatsAtTheEnd(const std::string& socket) {
  nlohmann::json stats;
  const TimestampNs end = MonotonicNowNs() + 300 * kSecond;
  while (MonotonicNowNs() < end) {
    const nlohmann::json status = Query(socket, "?STATUS;\n");
    if (reliability::Text(status, "state") == "finished") return Query(socket, "?STATS;\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return stats;
}

// carving.max_points / max_cells reach the carver from the configuration and
// bound the map: the cell cap holds for every insertion, Steiner grid points
// (carving.steiner_step_m / steiner_radius_m) included. The Steiner share of
// the vertices is measured with max_points: 1 (the grid follows the cameras,
// the same in every run of this deterministic drive).
TEST_F(SecurityTest, CarvingCapsFromTheConfigurationAreEnforced) {
  const std::string caps = "max_points: 150, max_cells: 1500";
  const std::string one = "max_points: 1";
  const std::string sparse = "steiner_step_m: 40, steiner_radius_m: 80, retire_distance_m: 130";
  std::map<std::string, nlohmann::json> maps;
  for (const std::string& carving : {std::string(""), caps, one, caps + ", " + sparse,
                                     one + ", " + sparse, "max_cells: 600, " + sparse, sparse}) {
    auto daemon = Start("carving: {" + carving + "}\n", Socket(), "max");
    ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon->Log();
    const nlohmann::json stats = StatsAtTheEnd(Socket());
    ASSERT_FALSE(stats.is_null()) << daemon->Log();
    StopDaemon(*daemon);
    std::fprintf(stderr, "carving {%s}: map %s\n", carving.c_str(), stats["map"].dump().c_str());
    maps[carving] = stats["map"];
    if (carving.rfind(caps, 0) == 0) {
      // The configuration reached the carver (the effective configuration is logged).
      EXPECT_NE(daemon->Log().find("max_points: 150"), std::string::npos);
      EXPECT_NE(daemon->Log().find("max_cells: 1500"), std::string::npos);
    }
  }
  auto value = [&](const std::string& run, const char* key) {
    return Number(nlohmann::json{{"m", maps[run]}}, {"m", key});
  };
  EXPECT_GT(value(caps, "points_total"), 150);  // the front-end offered more than the cap
  EXPECT_LT(value(caps, "points"), value("", "points"));
  EXPECT_LT(value(caps, "cells"), value("", "cells"));
  // Front-end points in the triangulation = vertices - Steiner vertices <= 150.
  EXPECT_LE(value(caps, "points") - (value(one, "points") - 1), 150);
  EXPECT_LE(value(caps + ", " + sparse, "points") - (value(one + ", " + sparse, "points") - 1),
            150);
  // The cell cap is a hard bound, with the default grid too.
  EXPECT_LE(value(caps, "cells"), 1500);
  EXPECT_LE(value(caps + ", " + sparse, "cells"), 1500);
  EXPECT_LE(value("max_cells: 600, " + sparse, "cells"), 600);
  EXPECT_LT(value("max_cells: 600, " + sparse, "points"), value(sparse, "points"));
  ::testing::Test::RecordProperty("cells_at_max_cells_600",
                                  static_cast<int>(value("max_cells: 600, " + sparse, "cells")));
}

}  // namespace
}  // namespace edgecarve
