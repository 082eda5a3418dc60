// edgecarved end to end on its live sources: a camera (GigE through Aravis'
// fake camera, or V4L2 through the LD_PRELOAD shim) streaming a generated
// drive, and the vehicle pose fused from an NMEA log and a candump log made
// from the same drive's ground truth, replayed on the daemon clock
// (sources.log_replay). Bad input is mixed into the logs and the DBC; the
// camera vanishes mid-stream and comes back. The daemon must keep running,
// count everything in its STATUS reply, and end with a manifold mesh.
// Every run records what it processed (--record); the camera runs' recordings
// are then replayed twice at --rate max: the same frames as the live run
// processed, and byte-identical meshes.
//
// Timing: the test picks an epoch a few seconds ahead; the logs are shifted
// so that the drive's first frame time maps to it, and the fake cameras
// serve frame k at epoch + k / fps (the GigE fake on its own frame grid,
// which the epoch is aligned to; the V4L2 shim in its drive mode, stamping
// each buffer with that time).
//
// The binary moves itself into a private network namespace before main()
// (as tests/drivers/aravis does), so the daemon child inherits a network
// with only loopback: the GigE traffic cannot leave the machine.
#include <arv.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

#include "daemon/state/journal.h"
#include "drivers/can/candump_log.h"
#include "drivers/replay/recording.h"
#include "tests/common/private_network.h"
#include "tests/common/test_support.h"
#include "tests/integration/daemon_process.h"
#include "tests/integration/integration_support.h"
#include "tests/integration/live_drive_fixture.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::BuiltProgram;
using testing::ChildProcess;

constexpr DurationNs kSecond = kNanosPerSecond;
constexpr int kFrames = 60;  // 12 s of drive at 5 Hz
constexpr double kFps = 5.0;

std::string g_netns_error;
const bool kPrivateNetwork = testing::EnterPrivateNetwork(&g_netns_error);

DurationNs PeriodNs() { return static_cast<DurationNs>(1e9 / kFps); }

class LiveSourcesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new testing::TempDir();
    drive_ = new testing::LiveDrive(testing::MakeLiveDrive(root_->path(), kFrames, kFps, &why_));
  }
  static void TearDownTestSuite() {
    delete drive_;
    delete root_;
  }
  void SetUp() override {
    if (drive_->dir.empty()) GTEST_SKIP() << why_;
    ASSERT_TRUE(fs::exists(BuiltProgram("edgecarved"))) << "build edgecarved";
    ASSERT_EQ(drive_->frames.size(), static_cast<std::size_t>(kFrames));
  }
  std::string Socket() const { return (dir_ / "q.sock").string(); }
  std::vector<std::string> Args() const {
    return {BuiltProgram("edgecarved").string(),
            "--config",
            (dir_ / "live.yaml").string(),
            "--state-dir",
            (dir_ / "state").string(),
            "--socket",
            Socket(),
            "--record",
            Recording().string()};
  }
  fs::path Recording() const { return dir_ / "rec"; }
  nlohmann::json Query(const std::string& what) const {
    std::string out;
    const int rc = testing::RunCtl(Socket(), what + " 2>&1", &out);
    if (rc != 0) return nlohmann::json();
    try {
      return nlohmann::json::parse(out);
    } catch (const nlohmann::json::exception&) {
      return nlohmann::json();
    }
  }
  // Polls STATUS until `done` holds or the timeout passes; the last reply.
  template <typename Pred>
  nlohmann::json WaitStatus(Pred done, DurationNs timeout_ns, ChildProcess& daemon) const {
    const TimestampNs end = MonotonicNowNs() + timeout_ns;
    nlohmann::json status;
    while (MonotonicNowNs() < end && daemon.Running()) {
      nlohmann::json s = Query("status");
      if (s.is_object() && s.contains("inputs")) {
        status = s;
        if (done(status)) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return status;
  }
  // An epoch `lead` ahead on the fake GigE camera's frame grid (multiples of
  // the period on CLOCK_MONOTONIC), on CLOCK_REALTIME.
  static TimestampNs GridEpoch(DurationNs lead) {
    const TimestampNs mono = MonotonicNowNs(), real = RealtimeNowNs();
    const TimestampNs slot = ((mono + lead) / PeriodNs() + 1) * PeriodNs();
    return slot + (real - mono);
  }
  // The counters every run with bad input must show, and the log lines.
  void ExpectBadInputReported(const nlohmann::json& status, const testing::LogFiles& logs,
                              const std::string& log) const {
    const nlohmann::json& in = status["inputs"];
    EXPECT_TRUE(in["poses"]["fused"].get<bool>()) << in.dump();
    EXPECT_GE(in["gnss"]["bad_input"].get<int>(), logs.bad.corrupt_sentences) << in.dump();
    EXPECT_EQ(in["can"]["unknown_ids"].get<int>(), logs.bad.unknown_can_frames) << in.dump();
    EXPECT_EQ(in["can"]["bad_input"].get<int>(), logs.bad.malformed_can_lines) << in.dump();
    EXPECT_EQ(in["can"]["dbc_errors"].get<int>(), logs.bad.dbc_errors) << in.dump();
    EXPECT_GT(in["can"]["odometry"].get<int>(), 500) << in.dump();
    EXPECT_GT(in["fusion"]["fixes_used"].get<int>(), kFrames / 2) << in.dump();
    EXPECT_GT(in["fusion"]["outputs"].get<int>(), 500) << in.dump();
    EXPECT_NE(log.find("skipping NMEA"), std::string::npos);
    EXPECT_NE(log.find("7AB"), std::string::npos) << "unknown CAN id logged";
    EXPECT_NE(log.find(logs.candump.string() + ":"), std::string::npos) << "bad log line";
    // The DBC problems are named by file:line when the daemon starts.
    EXPECT_NE(log.find(logs.dbc.string() + ":"), std::string::npos) << log;
  }
  // Polls STATUS until the core is idle: frames_processed stopped moving and
  // the frame queue is empty. *status: the last reply (kept when none came).
  void WaitUntilIdle(nlohmann::json* status, ChildProcess& daemon) const {
    std::uint64_t processed = 0;
    for (int i = 0; i < 300 && daemon.Running(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const nlohmann::json s = Query("status");
      if (!s.is_object()) continue;
      *status = s;
      const std::uint64_t now = s["frames_processed"].get<std::uint64_t>();
      const nlohmann::json stats = Query("stats");
      if (now == processed && stats.is_object() && stats["queues"]["frames_depth"] == 0) break;
      processed = now;
    }
  }
  // How both camera runs end: one reconnect, the bad input reported, enough
  // frames processed, then StopAndCheckMesh with more than 100 triangles.
  struct RunEnd {
    std::uint64_t frames_processed = 0;
    std::uint64_t live_triangles = 0;
    std::size_t triangles = 0;
  };
  RunEnd ExpectCameraRunEndAndStop(nlohmann::json& status, const nlohmann::json& stats,
                                   const testing::LogFiles& logs, const std::string& log,
                                   ChildProcess& daemon) const {
    // The recorder kept up with a 5 Hz camera: every processed frame is in.
    const nlohmann::json& record = stats["record"];
    EXPECT_EQ(record["state"], "recording") << record.dump();
    EXPECT_EQ(record["offered"], stats["frames"]["processed"]) << stats.dump();
    EXPECT_EQ(record["recorded"], record["offered"]) << record.dump();
    EXPECT_EQ(record["dropped_queue_full"], 0) << record.dump();
    EXPECT_EQ(record["dropped_write_failed"], 0) << record.dump();
    EXPECT_EQ(status["inputs"]["camera"]["reconnects"].get<int>(), 1) << status.dump();
    EXPECT_NE(log.find("reconnected"), std::string::npos) << log;
    ExpectBadInputReported(status, logs, log);
    RunEnd end;
    end.frames_processed = status["frames_processed"].get<std::uint64_t>();
    EXPECT_GE(end.frames_processed, static_cast<std::uint64_t>(kFrames / 4)) << stats.dump();
    end.live_triangles = status["mesh"]["triangles"].get<std::uint64_t>();
    end.triangles = StopAndCheckMesh(daemon);
    EXPECT_GT(end.triangles, 100u) << log;
    ExpectRecordingReplaysTheRun(record);
    ExpectRawLogsRecorded(status, logs);
    return end;
  }
  // The raw inputs are in the recording as read: every CAN frame of the
  // candump log (on the daemon clock: shifted, to the microsecond) and every
  // line of the NMEA log, corrupt ones included.
  void ExpectRawLogsRecorded(const nlohmann::json& status, const testing::LogFiles& logs) const {
    const auto shift = status["inputs"]["log_replay"]["shift_ns"].get<std::int64_t>();
    std::vector<CandumpLine> input, recorded;
    CandumpLine line;
    for (CandumpLogReader reader(logs.candump); reader.Next(&line);) input.push_back(line);
    ASSERT_TRUE(fs::exists(Recording() / "can.log"));
    CandumpLogReader reader(Recording() / "can.log");
    while (reader.Next(&line)) recorded.push_back(line);
    EXPECT_EQ(reader.BadLines(), 0u);
    ASSERT_EQ(recorded.size(), input.size());
    for (std::size_t i = 0; i < input.size(); ++i) {
      const CanFrame& a = input[i].frame;
      const CanFrame& b = recorded[i].frame;
      ASSERT_EQ(b.time_ns, (a.time_ns + shift) / 1000 * 1000) << i;
      ASSERT_EQ(b.id, a.id) << i;
      ASSERT_EQ(b.len, a.len) << i;
      ASSERT_TRUE(std::equal(a.data.begin(), a.data.begin() + a.len, b.data.begin())) << i;
    }
    auto lines = [](const fs::path& path) {
      std::ifstream in(path);
      std::vector<std::string> out;
      for (std::string l; std::getline(in, l);) {
        if (!l.empty() && l.back() == '\r') l.pop_back();
        out.push_back(l);
      }
      return out;
    };
    const std::vector<std::string> nmea = lines(logs.nmea);
    EXPECT_GT(nmea.size(), static_cast<std::size_t>(kFrames));
    EXPECT_EQ(lines(Recording() / "gnss.log"), nmea);
    std::printf(
        "raw logs: %zu CAN frames (%llu bytes), %zu NMEA lines (%llu bytes)\n", recorded.size(),
        static_cast<unsigned long long>(fs::file_size(Recording() / "can.log")), nmea.size(),
        static_cast<unsigned long long>(fs::file_size(Recording() / "gnss.log")));
  }
  // The recording replayed twice at --rate max with its own configuration:
  // the frames the live run processed (its final snapshot's count), and the
  // same mesh bytes both times.
  void ExpectRecordingReplaysTheRun(const nlohmann::json& record) const {
    const long long live_frames =
        testing::PlyFramesComment(testing::ReadFile(dir_ / "state" / "latest.ply"));
    ASSERT_GT(live_frames, 0);
    std::string meshes[2];
    for (int i = 0; i < 2; ++i) {
      const fs::path run = dir_ / ("replay" + std::to_string(i + 1));
      std::string log;
      meshes[i] = testing::ReplayOnceAtMaxRate(Recording(), run, &log);
      ASSERT_FALSE(meshes[i].empty()) << log;
      EXPECT_NE(log.find("replaying edgecarved recording"), std::string::npos) << log;
      EXPECT_EQ(testing::PlyFramesComment(meshes[i]), live_frames) << log;
    }
    EXPECT_TRUE(testing::PlyWithoutComments(meshes[0]) == testing::PlyWithoutComments(meshes[1]))
        << "two replays of one recording gave different meshes";
    const auto recorded = record["recorded"].get<std::uint64_t>();
    const auto bytes = record["bytes"].get<std::uint64_t>();
    std::printf(
        "recording: %llu frames, %llu bytes (%.0f bytes a frame, %.0f bytes a second at "
        "%g Hz); replayed twice: %lld frames, identical meshes\n",
        static_cast<unsigned long long>(recorded), static_cast<unsigned long long>(bytes),
        recorded > 0 ? static_cast<double>(bytes) / static_cast<double>(recorded) : 0.0,
        recorded > 0 ? static_cast<double>(bytes) / static_cast<double>(recorded) * kFps : 0.0,
        kFps, live_frames);
  }
  // SIGTERM, exit 0, final snapshot parses and is a 2-manifold; its triangles.
  std::size_t StopAndCheckMesh(ChildProcess& daemon) const {
    daemon.Signal(SIGTERM);
    const std::optional<int> code = daemon.Wait(30 * kSecond);
    EXPECT_TRUE(code.has_value()) << daemon.Log();
    if (code) {
      EXPECT_EQ(*code, 0) << daemon.Log();
    }
    const fs::path latest = dir_ / "state" / "latest.ply";
    EXPECT_TRUE(fs::exists(latest)) << daemon.Log();
    if (!fs::exists(latest)) return 0;
    const TriangleMesh mesh =
        testing::ParseManifold(testing::ReadFile(latest), nullptr, /*strict=*/true, "snapshot");
    return mesh.triangles.size();
  }

  static testing::TempDir* root_;
  static testing::LiveDrive* drive_;
  static std::string why_;
  testing::TempDir dir_;
};

testing::TempDir* LiveSourcesTest::root_ = nullptr;
testing::LiveDrive* LiveSourcesTest::drive_ = nullptr;
std::string LiveSourcesTest::why_;

// ---------------------------------------------------------------- GigE (Aravis)

struct FakeFrames {
  const testing::LiveDrive* drive = nullptr;
  TimestampNs epoch_ns = 0;
  std::atomic<std::uint64_t> served{0};
};

// Serves the frame whose drive time is nearest to now (frame 0 before the
// epoch, the last after the end): the fake camera fills on its frame grid,
// which the epoch sits on, so frame k goes out at epoch + k / fps.
void FillDriveFrame(ArvBuffer* b, void* data, guint32, guint32, ArvPixelFormat fmt) {
  auto* f = static_cast<FakeFrames*>(data);
  const int w = f->drive->intrinsics.width, h = f->drive->intrinsics.height;
  if (fmt != ARV_PIXEL_FORMAT_MONO_8 || arv_buffer_get_image_width(b) != w ||
      arv_buffer_get_image_height(b) != h) {
    return;
  }
  const double k = std::round(static_cast<double>(RealtimeNowNs() - f->epoch_ns) /
                              static_cast<double>(PeriodNs()));
  const auto n = static_cast<long>(f->drive->frames.size());
  const long i = std::clamp(static_cast<long>(k), 0L, n - 1);
  auto* dst = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(b, nullptr)));
  std::memcpy(dst, f->drive->frames[i].data(), f->drive->frames[i].size());
  ++f->served;
}

TEST_F(LiveSourcesTest, GigECameraWithCanAndNmeaLogsBuildsAManifoldMesh) {
  if (!kPrivateNetwork) {
    GTEST_SKIP() << "no private network namespace (" << g_netns_error
                 << "); GigE tests never run on the host network";
  }
  arv_disable_interface("USB3Vision");
  const testing::LogFiles logs = testing::WriteLogs(*drive_, dir_.path(), /*bad_input=*/true);
  FakeFrames frames;
  frames.drive = drive_;
  frames.epoch_ns = GridEpoch(8 * kSecond);
  auto start_camera = [&frames] {
    ArvGvFakeCamera* fake = arv_gv_fake_camera_new("127.0.0.1", "GVLIVE");
    EXPECT_TRUE(arv_gv_fake_camera_is_running(fake));
    arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(fake), FillDriveFrame,
                                     &frames);
    return fake;
  };
  ArvGvFakeCamera* fake = start_camera();
  char camera[512];
  std::snprintf(camera, sizeof camera,
                "driver: aravis, aravis: {camera: 'Aravis-Fake-GVLIVE@127.0.0.1', width: %d, "
                "height: %d, frame_rate_hz: %g, buffer_count: 8}",
                drive_->intrinsics.width, drive_->intrinsics.height, kFps);
  std::ofstream(dir_ / "live.yaml") << testing::LiveConfig(*drive_, logs, camera, frames.epoch_ns);
  ChildProcess daemon(Args(), {}, dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon.Log();

  // A third of the way through the drive the camera vanishes; it stays away
  // until the daemon has noticed (Aravis: no heartbeat answer, ~6 s), then
  // comes back and the driver reconnects.
  const TimestampNs kill_at = frames.epoch_ns + kFrames / 3 * PeriodNs();
  while (RealtimeNowNs() < kill_at && daemon.Running()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  g_object_unref(fake);
  fake = nullptr;
  const nlohmann::json lost = WaitStatus(
      [](const nlohmann::json& s) { return s["inputs"]["camera"]["device_errors"].get<int>() > 0; },
      30 * kSecond, daemon);
  ASSERT_TRUE(lost.is_object()) << daemon.Log();
  EXPECT_GT(lost["inputs"]["camera"]["device_errors"].get<int>(), 0) << daemon.Log();
  fake = start_camera();
  const std::uint64_t delivered_at_loss =
      lost["inputs"]["camera"]["delivered"].get<std::uint64_t>();

  // The drive ends, the poses end; the core catches up with the queued frames.
  const TimestampNs drive_end = frames.epoch_ns + kFrames * PeriodNs();
  nlohmann::json status = WaitStatus(
      [&](const nlohmann::json& s) {
        return RealtimeNowNs() > drive_end + 2 * kSecond &&
               s["inputs"]["camera"]["reconnects"].get<int>() >= 1;
      },
      60 * kSecond, daemon);
  WaitUntilIdle(&status, daemon);
  ASSERT_TRUE(daemon.Running()) << daemon.Log();
  const nlohmann::json stats = Query("stats");
  const std::string log = daemon.Log();
  ASSERT_TRUE(status.is_object()) << log;
  const nlohmann::json& cam = status["inputs"]["camera"];
  EXPECT_GT(cam["delivered"].get<std::uint64_t>(), delivered_at_loss) << "frames after reconnect";
  const RunEnd end = ExpectCameraRunEndAndStop(status, stats, logs, log, daemon);
  std::printf(
      "gige: %llu frames delivered, %llu processed, %llu without pose, %llu stale, reconnects "
      "%d, device errors %d, incomplete %d; mesh %llu live / %zu final triangles; fusion %d "
      "outputs from %d fixes and %d CAN samples\n",
      static_cast<unsigned long long>(cam["delivered"].get<std::uint64_t>()),
      static_cast<unsigned long long>(end.frames_processed),
      static_cast<unsigned long long>(stats["frames"]["dropped_no_pose"].get<std::uint64_t>()),
      static_cast<unsigned long long>(stats["frames"]["dropped_stale"].get<std::uint64_t>()),
      cam["reconnects"].get<int>(), cam["device_errors"].get<int>(),
      cam["incomplete_frames"].get<int>(), static_cast<unsigned long long>(end.live_triangles),
      end.triangles, status["inputs"]["fusion"]["outputs"].get<int>(),
      status["inputs"]["fusion"]["fixes_used"].get<int>(),
      status["inputs"]["can"]["odometry"].get<int>());
  if (fake != nullptr) g_object_unref(fake);
}

// ---------------------------------------------------------------- V4L2 (shim)

std::vector<std::string> ShimEnv(const testing::LiveDrive& drive, const std::string& frames,
                                 TimestampNs epoch) {
  // Under ASan the preloaded shim comes before the ASan runtime, which ASan
  // refuses unless told (as in tests/drivers/v4l2/v4l2_shim_test.cc).
  const char* asan = std::getenv("ASAN_OPTIONS");
  return {"LD_PRELOAD=" + std::string(FAKE_V4L2_SHIM_PATH),
          "ASAN_OPTIONS=" + std::string(asan != nullptr ? std::string(asan) + ":" : "") +
              "verify_asan_link_order=0",
          "FAKE_V4L2_PATH=/dev/video-fake0",
          "FAKE_V4L2_FORMAT=GREY",
          "FAKE_V4L2_WIDTH=" + std::to_string(drive.intrinsics.width),
          "FAKE_V4L2_HEIGHT=" + std::to_string(drive.intrinsics.height),
          "FAKE_V4L2_FPS=" + std::to_string(static_cast<int>(kFps)),
          "FAKE_V4L2_FRAMES=" + frames,
          "FAKE_V4L2_EPOCH_NS=" + std::to_string(epoch)};
}

std::string V4l2CameraYaml(const testing::LiveDrive& drive) {
  char camera[256];
  std::snprintf(camera, sizeof camera,
                "driver: v4l2, v4l2: {device: /dev/video-fake0, width: %d, height: %d, "
                "frame_rate_hz: %g, buffer_count: 4}",
                drive.intrinsics.width, drive.intrinsics.height, kFps);
  return camera;
}

TEST_F(LiveSourcesTest, V4l2CameraWithCanAndNmeaLogsBuildsAManifoldMesh) {
  const testing::LogFiles logs = testing::WriteLogs(*drive_, dir_.path(), /*bad_input=*/true);
  const std::string raw = testing::WriteRawFrames(*drive_, dir_.path());
  const TimestampNs epoch = RealtimeNowNs() + 5 * kSecond;
  std::ofstream(dir_ / "live.yaml")
      << testing::LiveConfig(*drive_, logs, V4l2CameraYaml(*drive_), epoch);
  std::vector<std::string> env = ShimEnv(*drive_, raw, epoch);
  // Every 11th buffer arrives with half its bytes; after 25 frames the
  // device vanishes for 1.5 s (once) and comes back.
  env.push_back("FAKE_V4L2_SHORT_EVERY=11");
  env.push_back("FAKE_V4L2_VANISH_AFTER=25");
  env.push_back("FAKE_V4L2_VANISH_ONCE=1");
  env.push_back("FAKE_V4L2_ABSENT_MS=1500");
  ChildProcess daemon(Args(), env, dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon.Log();

  const TimestampNs drive_end = epoch + kFrames * PeriodNs();
  nlohmann::json status =
      WaitStatus([&](const nlohmann::json&) { return RealtimeNowNs() > drive_end + 2 * kSecond; },
                 60 * kSecond, daemon);
  WaitUntilIdle(&status, daemon);
  ASSERT_TRUE(daemon.Running()) << daemon.Log();
  const nlohmann::json stats = Query("stats");
  const std::string log = daemon.Log();
  ASSERT_TRUE(status.is_object()) << log;
  const nlohmann::json& cam = status["inputs"]["camera"];
  EXPECT_GE(cam["conversion_errors"].get<int>(), 2) << status.dump();  // the short buffers
  EXPECT_EQ(cam["bad_input"].get<int>(), cam["conversion_errors"].get<int>());
  EXPECT_NE(log.find("camera lost"), std::string::npos) << log;
  const RunEnd end = ExpectCameraRunEndAndStop(status, stats, logs, log, daemon);
  std::printf(
      "v4l2: %llu frames delivered, %llu processed, %llu without pose, %llu stale, reconnects "
      "%d, wrong-size frames %d; mesh %llu live / %zu final triangles; fusion %d outputs\n",
      static_cast<unsigned long long>(cam["delivered"].get<std::uint64_t>()),
      static_cast<unsigned long long>(end.frames_processed),
      static_cast<unsigned long long>(stats["frames"]["dropped_no_pose"].get<std::uint64_t>()),
      static_cast<unsigned long long>(stats["frames"]["dropped_stale"].get<std::uint64_t>()),
      cam["reconnects"].get<int>(), cam["conversion_errors"].get<int>(),
      static_cast<unsigned long long>(end.live_triangles), end.triangles,
      status["inputs"]["fusion"]["outputs"].get<int>());
}

// A DBC that does not describe the mapped signal: CAN odometry is disabled
// with the reason in the log and the status, the daemon runs on GNSS alone.
TEST_F(LiveSourcesTest, UnusableDbcMappingFallsBackToGnssAndKeepsRunning) {
  testing::LogFiles logs = testing::WriteLogs(*drive_, dir_.path(), /*bad_input=*/false);
  const std::string raw = testing::WriteRawFrames(*drive_, dir_.path());
  {
    std::string dbc = testing::ReadFile(logs.dbc);
    const std::size_t at = dbc.find(" SG_ YawRate :");
    ASSERT_NE(at, std::string::npos);
    dbc.insert(at + 1, "x");  // "xSG_ YawRate": the line is no signal any more
    std::ofstream(logs.dbc, std::ios::binary) << dbc;
  }
  const TimestampNs epoch = RealtimeNowNs() + 3 * kSecond;
  std::ofstream(dir_ / "live.yaml")
      << testing::LiveConfig(*drive_, logs, V4l2CameraYaml(*drive_), epoch);
  ChildProcess daemon(Args(), ShimEnv(*drive_, raw, epoch), dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon.Log();
  const nlohmann::json status = WaitStatus(
      [](const nlohmann::json& s) { return s["inputs"]["poses"]["delivered"].get<int>() > 5; },
      30 * kSecond, daemon);
  ASSERT_TRUE(status.is_object()) << daemon.Log();
  const std::string disabled = status["inputs"]["can"]["disabled"].get<std::string>();
  EXPECT_NE(disabled.find("YawRate"), std::string::npos) << disabled;
  EXPECT_FALSE(status["inputs"]["poses"]["fused"].get<bool>());
  EXPECT_GT(status["inputs"]["poses"]["delivered"].get<int>(), 5);
  EXPECT_NE(daemon.Log().find("CAN odometry disabled"), std::string::npos) << daemon.Log();
  EXPECT_TRUE(daemon.Running());
  daemon.Signal(SIGTERM);
  const std::optional<int> code = daemon.Wait(30 * kSecond);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.Log();

  // A restart on live sources continues the map in its frame: the origin
  // persisted by the first run is kept even though the configuration now
  // names another (docs/DAEMON.md, "Resume rules").
  const nlohmann::json first_origin = status["origin"];
  {
    std::string config = testing::ReadFile(dir_ / "live.yaml");
    const std::size_t at = config.find("origin: [");
    ASSERT_NE(at, std::string::npos);
    const std::size_t comma = config.find(',', at);
    const double latitude = std::stod(config.substr(at + 9, comma - at - 9));
    char moved[32];
    std::snprintf(moved, sizeof moved, "%.12g", latitude + 0.001);  // about 110 m north
    config.replace(at + 9, comma - at - 9, moved);
    std::ofstream(dir_ / "live.yaml") << config;
  }
  ChildProcess again(Args(), ShimEnv(*drive_, raw, epoch), dir_ / "daemon2.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << again.Log();
  const nlohmann::json resumed = Query("status");
  ASSERT_TRUE(resumed.is_object()) << again.Log();
  EXPECT_TRUE(resumed["disk"]["resumed"].get<bool>()) << resumed.dump();
  EXPECT_EQ(resumed["disk"]["map"].get<int>(), 1);
  EXPECT_EQ(resumed["disk"]["run"].get<int>(), 2);
  EXPECT_EQ(resumed["origin"], first_origin) << "the map's origin is kept";
  EXPECT_NE(again.Log().find("is kept; the configured origin is not used"), std::string::npos)
      << again.Log();
  // The restart does not write into the first run's recording.
  EXPECT_EQ(resumed["record"]["dir"], Recording().string() + "-2") << resumed.dump();
  EXPECT_TRUE(fs::exists(Recording() / "recording.txt"));
  again.Signal(SIGTERM);
  const std::optional<int> code2 = again.Wait(30 * kSecond);
  ASSERT_TRUE(code2.has_value());
  EXPECT_EQ(*code2, 0) << again.Log();
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

// The `origin` records of a state directory's journal.
std::vector<nlohmann::json> OriginRecords(const fs::path& state) {
  std::vector<nlohmann::json> origins;
  for (const nlohmann::json& r : ReadJournal(state).records) {
    if (r.value("type", "") == "origin") origins.push_back(r);
  }
  return origins;
}

// Live sources without a configured origin on a fresh state directory: the
// first fix anchors the map, the journal persists it, and a restart (still
// without an origin in its configuration) continues in that frame.
TEST_F(LiveSourcesTest, TheFirstFixAnchorsANewMapAndARestartKeepsIt) {
  testing::LogFiles logs = testing::WriteLogs(*drive_, dir_.path(), /*bad_input=*/false);
  const std::string raw = testing::WriteRawFrames(*drive_, dir_.path());
  const TimestampNs epoch = RealtimeNowNs() + 3 * kSecond;
  std::string config = testing::LiveConfig(*drive_, logs, V4l2CameraYaml(*drive_), epoch);
  const std::size_t at = config.find("    origin: [");
  ASSERT_NE(at, std::string::npos);
  config.erase(at, config.find('\n', at) + 1 - at);
  std::ofstream(dir_ / "live.yaml") << config;

  nlohmann::json first_origin;
  {
    ChildProcess daemon(Args(), ShimEnv(*drive_, raw, epoch), dir_ / "daemon.log");
    ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon.Log();
    const nlohmann::json status = WaitStatus(
        [](const nlohmann::json& s) {
          return s.contains("origin") && s["frames_processed"].get<int>() > 0;
        },
        60 * kSecond, daemon);
    ASSERT_TRUE(status.is_object()) << daemon.Log();
    first_origin = status["origin"];
    daemon.Signal(SIGTERM);
    const std::optional<int> code = daemon.Wait(30 * kSecond);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 0) << daemon.Log();
    EXPECT_NE(daemon.Log().find("(persisted in the journal)"), std::string::npos) << daemon.Log();
  }
  // The anchor is the drive's first fix (the logs start at the drive's first pose).
  ASSERT_TRUE(first_origin.is_array() && first_origin.size() == 3) << first_origin.dump();
  EXPECT_NEAR(first_origin[0].get<double>(), drive_->origin.latitude_deg, 1e-6);
  EXPECT_NEAR(first_origin[1].get<double>(), drive_->origin.longitude_deg, 1e-6);
  std::vector<nlohmann::json> origins = OriginRecords(dir_ / "state");
  ASSERT_EQ(origins.size(), 1U);
  EXPECT_EQ(origins[0]["origin"], first_origin);
  // The recording made meanwhile says where it is too.
  const RecordingHeader recorded = ReadRecordingHeader(Recording() / "recording.txt");
  ASSERT_TRUE(recorded.origin.valid);
  EXPECT_NEAR(recorded.origin.latitude_deg, first_origin[0].get<double>(), 1e-9);

  ChildProcess again(Args(), ShimEnv(*drive_, raw, epoch), dir_ / "daemon2.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << again.Log();
  const nlohmann::json resumed = Query("status");
  ASSERT_TRUE(resumed.is_object()) << again.Log();
  EXPECT_TRUE(resumed["disk"]["resumed"].get<bool>()) << resumed.dump();
  EXPECT_EQ(resumed["origin"], first_origin) << "the persisted origin anchors the restart";
  again.Signal(SIGTERM);
  const std::optional<int> code = again.Wait(30 * kSecond);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << again.Log();
  EXPECT_EQ(OriginRecords(dir_ / "state").size(), 1U) << "a known origin is not written again";
}

}  // namespace
}  // namespace edgecarve
