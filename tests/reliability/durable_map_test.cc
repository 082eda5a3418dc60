// The map survives crashes and a full disk (docs/RELIABILITY.md, "Durable
// map"): the real edgecarved replays a generated drive in live-like,
// time-scaled replay (sources.replay.time_scale + a fixed anchor, so a
// restarted daemon joins the drive where it is "now", as on the vehicle),
// is SIGKILLed at seeded random moments and restarted on the same state
// directory with --resume, as systemd would; `edgecarvectl export` then
// gives the whole map, compared with an uninterrupted run of the same drive.
// Sizes come from the environment for the full run by hand:
// EDGECARVE_DURABLE_FRAMES (default 1000 = 3 km at 15 m/s, 5 Hz),
// EDGECARVE_DURABLE_KILLS (20), EDGECARVE_DURABLE_SCALE (5).
#include <Eigen/Geometry>
#include <fcntl.h>
#include <signal.h>

#include <array>
#include <map>
#include <random>
#include <set>
#include <unordered_set>

#include "daemon/state/map_state.h"
#include "tests/common/surface_overlap.h"
#include "tests/reliability/reliability_support.h"

namespace edgecarve {
namespace {

using reliability::kMs;
using reliability::kSecond;
using reliability::Number;
using reliability::Query;
using testing::BuiltProgram;
using testing::ChildProcess;
using testing::SurfaceArea;
namespace fs = std::filesystem;

int FromEnv(const char* name, int fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && std::atoi(value) > 0 ? std::atoi(value) : fallback;
}

// Triangles whose three (float) vertex positions occur more than once.
std::uint64_t RepeatedTriangles(const TriangleMesh& mesh) {
  std::unordered_set<std::string> seen;
  std::uint64_t repeated = 0;
  for (const auto& t : mesh.triangles) {
    std::array<std::string, 3> k;
    for (int i = 0; i < 3; ++i) {
      const float xyz[3] = {static_cast<float>(mesh.vertices[t[i]].x()),
                            static_cast<float>(mesh.vertices[t[i]].y()),
                            static_cast<float>(mesh.vertices[t[i]].z())};
      k[i] = std::string(reinterpret_cast<const char*>(xyz), sizeof xyz);
    }
    std::sort(k.begin(), k.end());
    repeated += seen.insert(k[0] + k[1] + k[2]).second ? 0 : 1;
  }
  return repeated;
}

// `edgecarvectl export` of a state directory; the mesh (empty on failure).
TriangleMesh ExportWithCtl(const fs::path& state, const fs::path& out, const std::string& extra,
                           std::string* output) {
  const int rc =
      testing::RunCommand("'" + BuiltProgram("edgecarvectl").string() + "' export --state-dir '" +
                              state.string() + "' -o '" + out.string() + "' " + extra,
                          output);
  if (rc != 0) return {};
  return ReadPlyFile(out);
}

class DurableMapTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new testing::TempDir();
    frames_ = FromEnv("EDGECARVE_DURABLE_FRAMES", 1000);
    const fs::path sim = BuiltProgram("edgecarve-sim");
    if (!fs::exists(sim)) {
      why_ = "edgecarve-sim not built";
      return;
    }
    // Sparse and fast: 5 Hz at 15 m/s, 3 m between frames.
    std::string output;
    const int rc = testing::RunCommand(
        "'" + sim.string() + "' --out '" + (root_->path() / "drive").string() + "' --frames " +
            std::to_string(frames_) +
            " --fps 5 --speed 15 --width 620 --height 188 --fx 360 --fy 360 --cx 310 --cy 94"
            " --no-lidar --no-gt-mesh --supersampling 1 --seed 3 --quiet",
        &output);
    if (rc != 0) {
      why_ = "edgecarve-sim failed: " + output;
      return;
    }
    for (const auto& e : fs::recursive_directory_iterator(root_->path() / "drive")) {
      if (e.is_directory() && e.path().filename() == "image_00") {
        drive_ = new fs::path(e.path().parent_path());
      }
    }
  }
  static void TearDownTestSuite() {
    delete drive_;
    drive_ = nullptr;
    delete root_;
  }
  void SetUp() override {
    if (drive_ == nullptr) GTEST_SKIP() << why_;
    ASSERT_TRUE(fs::exists(BuiltProgram("edgecarved"))) << "build edgecarved";
  }

  // Config of a live-like replay whose first record is due at `anchor_ns`.
  // Snapshots every second of drive time (scaled like the replay).
  void WriteConfig(TimestampNs anchor_ns, double scale, const std::string& extra) {
    std::ofstream(dir_ / "c.yaml") << reliability::DaemonConfig(
        "snapshots: {period_s: " + std::to_string(std::max(0.1, 1.0 / scale)) +
        ", keep: 3}\n"
        "sources:\n  replay: {time_scale: " +
        std::to_string(scale) + ", anchor_realtime_ns: " + std::to_string(anchor_ns) + "}\n" +
        extra);
  }
  std::vector<std::string> Args(const fs::path& state) const {
    std::vector<std::string> args = testing::ReplayDaemonArgs(dir_.path(), *drive_, "realtime");
    args[6] = state.string();  // --state-dir
    args.push_back("--resume");
    args.push_back("--once");
    return args;
  }
  std::string Socket() const { return (dir_ / "q.sock").string(); }
  double DriveSeconds(double scale) const { return frames_ / 5.0 / scale; }

  static testing::TempDir* root_;
  static fs::path* drive_;
  static int frames_;
  static std::string why_;
  testing::TempDir dir_;
};

testing::TempDir* DurableMapTest::root_ = nullptr;
fs::path* DurableMapTest::drive_ = nullptr;
int DurableMapTest::frames_ = 0;
std::string DurableMapTest::why_;

TEST_F(DurableMapTest, SigkillsAndRestartsKeepEveryWrittenChunkInOneFrame) {
  const int kills = FromEnv("EDGECARVE_DURABLE_KILLS", 20);
  const double scale = FromEnv("EDGECARVE_DURABLE_SCALE", 5);
  const DurationNs drive_ns = SecondsToNanos(DriveSeconds(scale));

  // 1. Uninterrupted.
  WriteConfig(RealtimeNowNs() + 2 * kSecond, scale, "");
  {
    ChildProcess daemon(Args(dir_ / "whole"), {}, dir_ / "whole.log");
    const auto rc = daemon.Wait(drive_ns + 120 * kSecond);
    ASSERT_TRUE(rc.has_value());
    ASSERT_EQ(*rc, 0) << daemon.Log();
  }
  std::string output;
  const TriangleMesh whole = ExportWithCtl(dir_ / "whole", dir_ / "whole.ply", "", &output);
  ASSERT_GT(whole.triangles.size(), 1000U) << output;

  // 2. The same drive, killed at seeded moments and restarted each time.
  const TimestampNs anchor = RealtimeNowNs() + 2 * kSecond;
  const TimestampNs end = anchor + drive_ns;
  WriteConfig(anchor, scale, "");
  std::mt19937 random(19);
  // Spread the kills over the drive, leaving room for the restarts: the
  // gaps (from a run's first frame to its kill) add up to about 80 % of it.
  const double mean_gap_s = 0.8 * NanosToSeconds(drive_ns) / (kills + 1);
  std::uniform_real_distribution<double> gap_s(0.3 * mean_gap_s, 1.7 * mean_gap_s);
  std::map<std::uint64_t, double> reported;  // run -> chunks written, just before its kill
  double live_area_at_kills = 0.0;
  int landed = 0;
  const fs::path state = dir_ / "killed";
  DurationNs down_ns = 0;  // from each kill to the next run's first processed frame
  TimestampNs killed_at = 0;
  for (int k = 0; k <= kills; ++k) {
    ChildProcess daemon(Args(state), {}, dir_ / ("killed-" + std::to_string(k) + ".log"));
    if (killed_at != 0) {
      while (daemon.Running() && RealtimeNowNs() < end) {
        const nlohmann::json st = Query(Socket(), "?STATUS;\n", 1);
        if (!st.is_null() && st.value("frames_processed", 0) > 0) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      down_ns += MonotonicNowNs() - killed_at;
      killed_at = 0;
    }
    if (k == kills) {  // the last run maps to the end of the drive
      const auto rc = daemon.Wait(drive_ns + 120 * kSecond);
      ASSERT_TRUE(rc.has_value());
      EXPECT_EQ(*rc, 0) << daemon.Log();
      break;
    }
    const TimestampNs kill_at = MonotonicNowNs() + SecondsToNanos(gap_s(random));
    nlohmann::json stats;
    while (MonotonicNowNs() < kill_at && daemon.Running()) {
      const nlohmann::json s = Query(Socket(), "?STATS;\n", 1);
      if (!s.is_null()) stats = s;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!daemon.Running() || RealtimeNowNs() > end) {  // the drive is over: no more kills
      const auto rc = daemon.Wait(120 * kSecond);
      ASSERT_TRUE(rc.has_value());
      EXPECT_EQ(*rc, 0) << daemon.Log();
      break;
    }
    daemon.Signal(SIGKILL);
    killed_at = MonotonicNowNs();
    const auto rc = daemon.Wait(10 * kSecond);
    ASSERT_TRUE(rc.has_value());
    ASSERT_EQ(*rc, -SIGKILL) << daemon.Log();
    ++landed;
    if (stats.is_object() && stats.contains("disk")) {
      const auto run = stats["disk"]["run"].get<std::uint64_t>();
      reported[run] = Number(stats, {"disk", "chunks_written"});
    }
    // What was live when it died: its newest live snapshot (lost at most
    // since then, up to snapshots.period_s more).
    std::error_code error;
    if (fs::exists(state / "latest.ply", error)) {
      live_area_at_kills += SurfaceArea(ReadPlyFile(state / "latest.ply"));
    }
  }
  EXPECT_GE(landed, kills * 3 / 4) << "most kills must land while mapping";

  // 3. The map: every chunk reported written is in the journal.
  const StateDirectory dir = LoadStateDirectory(state);
  ASSERT_EQ(dir.maps.size(), 1U) << "every restart resumed the same map";
  const MapState& map = dir.maps.front();
  EXPECT_EQ(map.runs.size(), static_cast<std::size_t>(landed + 1));
  std::map<std::uint64_t, std::set<std::uint64_t>> chunks;  // run -> own chunks in the journal
  std::uint64_t piece_triangles = 0;
  for (const FrozenPiece& p : map.pieces) {
    if (p.surface_run == p.run) chunks[p.run].insert(p.chunk);
    piece_triangles += p.triangles;
  }
  for (const auto& [run, count] : reported) {
    EXPECT_GE(chunks[run].size(), static_cast<std::size_t>(count)) << "run " << run;
  }
  const TriangleMesh killed = ExportWithCtl(state, dir_ / "killed.ply", "", &output);
  ASSERT_GT(killed.triangles.size(), 0U) << output;
  EXPECT_GE(killed.triangles.size(), piece_triangles);
  EXPECT_EQ(RepeatedTriangles(killed), 0U) << "no triangle twice";
  // Oriented and edge-manifold within each run's part, its last live
  // snapshot (frozen by the next run) included: where a kill left that
  // snapshot older than a chunk, the newer chunk wins (docs/DAEMON.md,
  // "Resume rules").
  // Each run goes on from the previous one's live surface, so it builds
  // next to the earlier runs' surface, not over it: the area of each run's
  // part within 0.25 m of the earlier runs' parts, not the same triangles.
  std::uint64_t bad_edges = 0;
  std::uint64_t part_edges = 0;
  double built_again = 0.0;
  TriangleMesh earlier;
  for (std::uint64_t run : map.runs) {
    const TriangleMesh part =
        ExportWithCtl(state, dir_ / "run.ply", "--run " + std::to_string(run), &output);
    const TopologyReport t = AnalyzeTopology(part);
    bad_edges += t.non_manifold_edges + t.inconsistent_edges;
    part_edges += t.edges;
    EXPECT_EQ(t.invalid_indices, 0U);
    built_again += testing::AreaBuiltAgain(part, earlier, 0.25);
    const auto base = static_cast<std::uint32_t>(earlier.vertices.size());
    earlier.vertices.insert(earlier.vertices.end(), part.vertices.begin(), part.vertices.end());
    for (const auto& tri : part.triangles) {
      earlier.triangles.push_back({tri[0] + base, tri[1] + base, tri[2] + base});
    }
  }
  EXPECT_EQ(bad_edges, 0U) << "non-manifold or inconsistent edges within the runs' parts";

  const double whole_area = SurfaceArea(whole), killed_area = SurfaceArea(killed);
  const double lost = whole_area - killed_area;
  // The drive the daemon never saw while it was down (restart + start-up,
  // times the time scale), as a share of the map.
  const double missed_share = std::min(1.0, NanosToSeconds(down_ns) / NanosToSeconds(drive_ns));
  std::fprintf(
      stderr,
      "durable: %d frames, %d kills landed, %zu runs; uninterrupted %zu triangles "
      "%.0f m2; killed %zu triangles %.0f m2 (%zu from %zu pieces); lost %.0f m2 "
      "(%.1f %%), live at the kills %.0f m2; down %.1f s of %.1f s (%.1f %% of the "
      "drive unseen); bad edges %llu of %llu; built again over earlier runs %.0f m2 "
      "(%.2f %%)\n",
      frames_, landed, map.runs.size(), whole.triangles.size(), whole_area, killed.triangles.size(),
      killed_area, static_cast<std::size_t>(piece_triangles), map.pieces.size(), lost,
      100.0 * lost / whole_area, live_area_at_kills, NanosToSeconds(down_ns),
      NanosToSeconds(drive_ns), 100.0 * missed_share, static_cast<unsigned long long>(bad_edges),
      static_cast<unsigned long long>(part_edges), built_again, 100.0 * built_again / whole_area);
  ::testing::Test::RecordProperty("lost_m2", static_cast<int>(lost));
  ::testing::Test::RecordProperty("live_at_kills_m2", static_cast<int>(live_area_at_kills));
  ::testing::Test::RecordProperty("built_again_m2", static_cast<int>(built_again));
  // Lost: what was live at the kills (since their last live snapshot, at
  // most what latest.ply held then) and the drive unseen while down.
  EXPECT_LE(lost, live_area_at_kills + missed_share * whole_area);
  // Measured 0.14-0.37 % (the retirement seam of the carried-on runs).
  EXPECT_LT(built_again, 0.01 * whole_area);
}

// The state directory on a small tmpfs (private mount namespace) that fills
// up while mapping (the test fills it through /proc/<pid>/root once chunks
// are stored): the daemon keeps mapping and serving, STATUS says the disk
// budget is reached, everything written before stays readable, and storing
// resumes when space returns.
TEST_F(DurableMapTest, FullTmpfsKeepsServingSaysSoAndDamagesNothing) {
  const fs::path state = dir_ / "small";
  fs::create_directories(state);
  std::string probe;
  std::vector<std::string> args = reliability::OnPrivateTmpfs(state, &probe);
  if (args.empty()) {
    GTEST_SKIP() << "cannot mount a tmpfs in a private mount namespace (needs CAP_SYS_ADMIN): "
                 << probe;
  }
  const double scale = FromEnv("EDGECARVE_DURABLE_SCALE", 5);
  WriteConfig(RealtimeNowNs() + 2 * kSecond, scale, "map: {min_free_mb: 1}\n");
  for (const std::string& a : Args(state)) args.push_back(a);
  args.pop_back();  // no --once: it keeps serving the map
  testing::NotifyListener notify(dir_ / "notify.sock");
  ChildProcess daemon(args, {"NOTIFY_SOCKET=" + notify.Path().string()}, dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon.Log();
  const fs::path inside =
      fs::path("/proc/" + std::to_string(daemon.Pid()) + "/root") / state.relative_path();
  const DurationNs drive_ns = SecondsToNanos(DriveSeconds(scale));
  nlohmann::json stats = reliability::WaitForStats(Socket(), drive_ns, [](const nlohmann::json& s) {
    return Number(s, {"disk", "chunks_written"}) >= 5;
  });
  ASSERT_GE(Number(stats, {"disk", "chunks_written"}), 5) << daemon.Log();
  // Fill the file system.
  const fs::path filler = inside / "filler";
  {
    const int fd = open(filler.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    ASSERT_GE(fd, 0) << filler << ": " << std::strerror(errno);
    const std::string block(1 << 16, 'x');
    while (write(fd, block.data(), block.size()) > 0) {
    }
    close(fd);
  }
  const StateDirectory before = LoadStateDirectory(inside);
  ASSERT_EQ(before.maps.size(), 1U);
  const std::size_t pieces_before = before.maps[0].pieces.size();
  stats = reliability::WaitForStats(Socket(), 30 * kSecond, [](const nlohmann::json& s) {
    return Number(s, {"disk", "chunks_not_stored"}) >= 2;
  });
  ASSERT_GE(Number(stats, {"disk", "chunks_not_stored"}), 2) << stats.dump() << daemon.Log();
  const double taken = Number(stats, {"frames", "taken"});
  // It keeps mapping and serving while full.
  stats = reliability::WaitForStats(Socket(), 30 * kSecond, [&](const nlohmann::json& s) {
    return Number(s, {"frames", "taken"}) >= taken + 10;
  });
  EXPECT_GE(Number(stats, {"frames", "taken"}), taken + 10) << "the core stopped while full";
  const nlohmann::json status = Query(Socket(), "?STATUS;\n");
  ASSERT_FALSE(status.is_null());
  EXPECT_TRUE(status["disk"]["budget_reached"].get<bool>()) << status.dump();
  // The progress line (the same text as sd_notify STATUS) comes every
  // log.progress_period_s (1 s here).
  std::string log = daemon.Log();
  for (int i = 0; i < 50 && log.find("chunks not stored") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    log = daemon.Log();
  }
  EXPECT_NE(log.find("disk budget reached"), std::string::npos) << log;
  EXPECT_NE(log.find("chunks not stored"), std::string::npos) << "progress / sd_notify line";
  bool notified = false;  // sd_notify STATUS= (once a second)
  for (int i = 0; i < 400 && !notified; ++i) {
    const auto datagram = notify.Receive(100 * kMs);
    notified = datagram && datagram->second.find("STATUS=") != std::string::npos &&
               datagram->second.find("disk budget reached") != std::string::npos;
  }
  EXPECT_TRUE(notified) << "no sd_notify STATUS saying the disk budget is reached";
  // Everything the journal names is intact and exports.
  const StateDirectory after = LoadStateDirectory(inside);
  ASSERT_EQ(after.maps.size(), 1U);
  EXPECT_GE(after.maps[0].pieces.size(), pieces_before);
  for (const FrozenPiece& p : after.maps[0].pieces) {
    const TriangleMesh piece = ReadPlyFile(inside / p.file);
    EXPECT_EQ(piece.triangles.size(), p.triangles) << p.file;
  }
  std::string output;
  const TriangleMesh map = ExportWithCtl(inside, dir_ / "small.ply", "", &output);
  EXPECT_GT(map.triangles.size(), 0U) << output;
  // Space again: chunks are stored again.
  fs::remove(filler);
  const double written = Number(stats, {"disk", "chunks_written"});
  stats = reliability::WaitForStats(Socket(), 30 * kSecond, [&](const nlohmann::json& s) {
    return Number(s, {"disk", "chunks_written"}) > written &&
           !s["disk"]["budget_reached"].get<bool>();
  });
  EXPECT_GT(Number(stats, {"disk", "chunks_written"}), written) << stats.dump();
  std::fprintf(stderr,
               "tmpfs: full with %zu pieces stored; %g chunks (%g triangles) not stored; export "
               "%zu triangles; storing again after the space returned\n",
               pieces_before, Number(stats, {"disk", "chunks_not_stored"}),
               Number(stats, {"disk", "triangles_not_stored"}), map.triangles.size());
  daemon.Signal(SIGTERM);
  const auto rc = daemon.Wait(60 * kSecond);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0) << daemon.Log();
}

}  // namespace
}  // namespace edgecarve
