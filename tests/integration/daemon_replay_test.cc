// edgecarved end to end on a generated drive: queries during the run with
// edgecarvectl and a raw socket client, snapshots on disk, SIGTERM.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <fstream>
#include <thread>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "tests/common/test_support.h"
#include "tests/integration/daemon_process.h"
#include "tests/integration/integration_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::BuiltProgram;
using testing::ChildProcess;
using testing::ParseManifold;
using testing::RawClient;
using testing::RunCommand;

constexpr DurationNs kSecond = kNanosPerSecond;

class DaemonReplayTest : public testing::GeneratedDriveTest<50> {
 protected:
  void SetUp() override {
    GeneratedDriveTest::SetUp();
    if (IsSkipped()) return;
    ASSERT_TRUE(fs::exists(BuiltProgram("edgecarved"))) << "build edgecarved";
    ASSERT_TRUE(fs::exists(BuiltProgram("edgecarvectl"))) << "build edgecarvectl";
  }
  void WriteConfig(const std::string& extra, int keep = 3) const {
    std::ofstream(ConfigPath()) << "snapshots: {period_s: 0.5, keep: " << keep
                                << ", view_period_s: 0.1}\n"
                                << extra;
  }
  std::string Ctl(const std::string& args, int* rc) const {
    std::string output;
    *rc = testing::RunCtl(Socket(), args, &output);
    return output;
  }
};

TEST_F(DaemonReplayTest, QueriesDuringTheRunSnapshotsAndSigterm) {
  WriteConfig("");
  ChildProcess daemon(DaemonArgs("realtime"), {}, dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 20 * kSecond)) << daemon.Log();

  // Wait until the map has triangles (the drive lasts 5 s in real time).
  nlohmann::json status;
  for (int i = 0; i < 200; ++i) {
    int rc = 0;
    const std::string out = Ctl("status", &rc);
    ASSERT_EQ(rc, 0) << out;
    status = nlohmann::json::parse(out);
    if (status["mesh"]["triangles"].get<std::uint64_t>() > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(status["class"], "STATUS");
  EXPECT_EQ(status["state"], "running");  // queried during the run
  ASSERT_GT(status["mesh"]["triangles"].get<std::uint64_t>(), 0U) << daemon.Log();

  // edgecarvectl mesh -o FILE.
  int rc = 0;
  const std::string mesh_out = Ctl("mesh -o '" + (dir_ / "ctl.ply").string() + "'", &rc);
  ASSERT_EQ(rc, 0) << mesh_out;
  const std::string ctl_ply = testing::ReadFile(dir_ / "ctl.ply");
  EXPECT_GT(ParseManifold(ctl_ply, nullptr, /*strict=*/false).triangles.size(), 0U);
  // edgecarvectl stats and watch.
  const nlohmann::json stats = nlohmann::json::parse(Ctl("stats", &rc));
  EXPECT_EQ(rc, 0);
  EXPECT_GT(stats["frames"]["processed"].get<std::uint64_t>(), 0U);
  EXPECT_TRUE(stats["stages"].contains("frontend"));
  EXPECT_TRUE(stats["queues"].contains("frames_depth"));
  EXPECT_TRUE(stats["budget"].contains("overruns"));
  const std::string watched = Ctl("watch -n 1 -x 10", &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(watched.find("\"class\":\"SNAPSHOT\""), std::string::npos) << watched;

  // A raw client: banner, malformed request, STATUS, MESH with the PLY bytes.
  RawClient raw(Socket());
  ASSERT_TRUE(raw.Connected());
  EXPECT_EQ(nlohmann::json::parse(raw.Line())["class"], "VERSION");
  raw.Send("?NONSENSE;\n");
  EXPECT_EQ(nlohmann::json::parse(raw.Line())["class"], "ERROR");
  raw.Send("?MESH;\n");
  const nlohmann::json header = nlohmann::json::parse(raw.Line());
  ASSERT_EQ(header["class"], "MESH");
  const std::string bytes = raw.Bytes(header["bytes"].get<std::size_t>());
  ASSERT_EQ(bytes.size(), header["bytes"].get<std::size_t>());
  const TriangleMesh mesh = ParseManifold(bytes, nullptr, /*strict=*/false);
  EXPECT_GT(mesh.triangles.size(), 0U);
  raw.Send("?MESH={\"center\":[0,0,0],\"radius\":15};\n");
  const nlohmann::json part = nlohmann::json::parse(raw.Line());
  ASSERT_EQ(part["class"], "MESH");
  EXPECT_LE(
      ParseManifold(raw.Bytes(part["bytes"].get<std::size_t>()), nullptr, false).triangles.size(),
      mesh.triangles.size() + 1000);  // a later map may have grown; the part parses

  // Snapshots on disk: numbered files and the stable latest name.
  const fs::path latest = dir_ / "state" / "latest.ply";
  ASSERT_TRUE(fs::is_symlink(latest));
  {
    std::uint64_t sequence = 0;
    ParseManifold(testing::ReadFile(latest), &sequence, /*strict=*/false);
    EXPECT_GE(sequence, 1U);
  }

  // SIGTERM: exit 0 within 2 s with a final snapshot.
  ASSERT_TRUE(daemon.Running()) << "the replay ended before the queries; " << daemon.Log();
  const std::string before = fs::read_symlink(latest).string();
  const TimestampNs start = MonotonicNowNs();
  daemon.Signal(SIGTERM);
  const std::optional<int> status_code = daemon.Wait(5 * kSecond);
  const DurationNs took = MonotonicNowNs() - start;
  ASSERT_TRUE(status_code.has_value()) << daemon.Log();
  EXPECT_EQ(*status_code, 0) << daemon.Log();
  EXPECT_LT(took, 2 * kSecond);
  EXPECT_NE(fs::read_symlink(latest).string(), before);  // the final snapshot
  // The final map is a 2-manifold.
  ParseManifold(testing::ReadFile(latest));
  int snapshots = 0;
  int inputs = 0;  // the back-end input kept beside each snapshot, rotated with it
  for (const auto& entry : fs::directory_iterator(dir_ / "state")) {
    if (entry.path().filename().string().rfind("mesh-", 0) != 0) continue;
    ++(entry.path().extension() == ".input" ? inputs : snapshots);
  }
  EXPECT_LE(snapshots, 3);  // keep: 3
  EXPECT_GE(snapshots, 2);
  EXPECT_LE(inputs, snapshots);
  EXPECT_GE(inputs, 1);
  EXPECT_FALSE(fs::exists(Socket()));  // removed on exit
  EXPECT_NE(daemon.Log().find("summary: frames"), std::string::npos);
}

TEST_F(DaemonReplayTest, LosslessOnceProcessesEveryFrame) {
  WriteConfig("", 1000);
  std::vector<std::string> args = DaemonArgs("max");
  args.push_back("--once");
  ChildProcess daemon(args, {}, dir_ / "daemon.log");
  const std::optional<int> status = daemon.Wait(120 * kSecond);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 0) << daemon.Log();
  const std::string log = daemon.Log();
  EXPECT_NE(log.find("frames 50/50 processed, 0 dropped"), std::string::npos) << log;
  // The carving invariant held after every back-end update.
  EXPECT_NE(log.find("carving: 0 updates left a live camera outside carved space"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("real-time factor"), std::string::npos);
  EXPECT_NE(log.find("mesh " + (dir_ / "state").string()), std::string::npos);
  EXPECT_NE(log.find("effective configuration"), std::string::npos);
  EXPECT_GT(ParseManifold(testing::ReadFile(dir_ / "state" / "latest.ply")).triangles.size(), 100U);
  // Every snapshot of the run, not only the last, is an oriented manifold.
  int snapshots = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir_ / "state")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("mesh-", 0) != 0 || e.path().extension() != ".ply") continue;
    const TopologyReport topo = AnalyzeTopology(ReadPlyFile(e.path()));
    EXPECT_TRUE(topo.IsOrientedManifold()) << name << ": " << topo.Summary();
    ++snapshots;
  }
  EXPECT_GE(snapshots, 1);
  // Replay also leaves every accepted front-end point beside the mesh.
  PlyMetadata points_metadata;
  const PlyPointCloud points =
      ReadPlyPointCloudFile(dir_ / "state" / "points.ply", &points_metadata);
  EXPECT_GT(points.points.size(), 100U);
  EXPECT_EQ(points_metadata.frame, "enu");
  EXPECT_TRUE(points_metadata.origin.valid);
  ASSERT_NE(points.Scalar("reprojection_error_px"), nullptr);
}

TEST_F(DaemonReplayTest, SocketActivationUsesTheInheritedSocket) {
  WriteConfig("");
  std::vector<std::string> args = {"/usr/bin/systemd-socket-activate", "-l", Socket()};
  // The activator passes only the environment it is told to (a TSan tree's
  // suppressions must reach the daemon).
  if (std::getenv("TSAN_OPTIONS") != nullptr) {
    args.insert(args.end(), {"-E", "TSAN_OPTIONS"});
  }
  for (const std::string& a : DaemonArgs("realtime")) args.push_back(a);
  ChildProcess activator(args, {}, dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 10 * kSecond)) << activator.Log();
  RawClient raw(Socket());  // this connection triggers the exec of the daemon
  ASSERT_TRUE(raw.Connected());
  EXPECT_EQ(nlohmann::json::parse(raw.Line())["class"], "VERSION") << activator.Log();
  raw.Send("?STATUS;\n");
  EXPECT_EQ(nlohmann::json::parse(raw.Line())["class"], "STATUS");
  activator.Signal(SIGTERM);  // the daemon replaced the activator (same pid)
  const std::optional<int> status = activator.Wait(10 * kSecond);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 0) << activator.Log();
  EXPECT_NE(activator.Log().find("serving the socket passed by systemd"), std::string::npos)
      << activator.Log();
}

TEST_F(DaemonReplayTest, CheckConfigReportsFileAndLine) {
  std::ofstream(dir_ / "bad.yaml") << "server:\n  max_clients: 3\n";
  std::string output;
  EXPECT_EQ(RunCommand("'" + BuiltProgram("edgecarved").string() + "' --check-config '" +
                           (dir_ / "bad.yaml").string() + "'",
                       &output),
            1);
  EXPECT_NE(output.find("bad.yaml:2:3: server.max_clients"), std::string::npos) << output;
  std::ofstream(dir_ / "good.yaml") << "server:\n  max_clients: 100\n";
  EXPECT_EQ(RunCommand("'" + BuiltProgram("edgecarved").string() + "' --check-config '" +
                           (dir_ / "good.yaml").string() + "'",
                       &output),
            0);
  EXPECT_EQ(RunCommand("'" + BuiltProgram("edgecarved").string() + "' --bogus", &output), 2);
  EXPECT_EQ(RunCommand("'" + BuiltProgram("edgecarved").string() + "' --version", &output), 0);
}

// Whether `edgecarved --version` lists `backend` (a build may leave it out).
bool BuiltWith(const std::string& backend) {
  std::string output;
  RunCommand("'" + BuiltProgram("edgecarved").string() + "' --version", &output);
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(" backends:") == std::string::npos) continue;
    if ((line + " ").find(" " + backend + " ") != std::string::npos) return true;
  }
  return false;
}

TEST_F(DaemonReplayTest, LiveSourceFailureNamesTheDevice) {
  if (!BuiltWith("v4l2") || !BuiltWith("gpsd")) GTEST_SKIP() << "built without v4l2 or gpsd";
  std::ofstream(dir_ / "live.yaml")
      << "sources:\n"
         "  camera: {driver: v4l2, fx: 500, fy: 500, cx: 320, cy: 240,\n"
         "           v4l2: {device: /nonexistent/video9, width: 640, height: 480}}\n"
         "  gnss: {driver: gpsd, origin: [45, 9, 100], gpsd: {unix_socket: /nonexistent/gpsd}}\n"
         "  vehicle_from_camera: {from_source: false}\n";
  ChildProcess daemon(
      {BuiltProgram("edgecarved").string(), "--config", (dir_ / "live.yaml").string(),
       "--state-dir", (dir_ / "state").string(), "--socket", Socket()},
      {}, dir_ / "daemon.log");
  const std::optional<int> status = daemon.Wait(20 * kSecond);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 1);
  EXPECT_NE(daemon.Log().find("/nonexistent/video9"), std::string::npos) << daemon.Log();
}

}  // namespace
}  // namespace edgecarve
