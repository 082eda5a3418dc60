// edgecarved --record on a generated drive replayed at --rate max (lossless,
// so every run processes the same frames and the maps can be compared byte
// for byte):
//  - the recording replays, twice, to the mesh of the run that recorded it;
//  - a recording onto a file system that fills up (a 1 MiB tmpfs in a
//    private mount namespace) drops and counts frames, stays readable, and
//    the map is the one of a run without recording;
//  - max_bytes stops the recording, mapping goes on unchanged;
//  - a recorder killed mid-drive leaves a recording that replays.
// The live-camera recordings are in live_sources_test.cc.
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <regex>
#include <thread>

#include "drivers/replay/recording.h"
#include "tests/integration/integration_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::ChildProcess;

constexpr int kFrames = 30;

// A private mount namespace, entered before main() (while the binary has a
// single thread), so that the tmpfs a test mounts is seen by its daemon
// child and by nobody else. The reason it failed otherwise.
std::string EnterPrivateMounts() {
  if (unshare(CLONE_NEWNS) != 0) return std::string("unshare(CLONE_NEWNS): ") + strerror(errno);
  if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
    return std::string("making / private: ") + strerror(errno);
  }
  return {};
}
const std::string kPrivateMountsError = EnterPrivateMounts();

// The numbers of the summary line "recorded R of O frames, B bytes
// (dropped: queue full Q, write failed W, after the limit L, low disk space S), STATE".
struct RecordSummary {
  long long recorded = -1, offered = -1, bytes = -1, queue_full = -1, write_failed = -1,
            after_limit = -1, low_space = -1;
  std::string state;
};

RecordSummary ParseRecordSummary(const std::string& log) {
  static const std::regex line(
      "recorded ([0-9]+) of ([0-9]+) frames, ([0-9]+) bytes \\(dropped: queue full ([0-9]+), "
      "write failed ([0-9]+), after the limit ([0-9]+), low disk space ([0-9]+)\\), ([a-z_]+)");
  std::smatch m;
  RecordSummary s;
  if (!std::regex_search(log, m, line)) return s;
  s.recorded = std::stoll(m[1]);
  s.offered = std::stoll(m[2]);
  s.bytes = std::stoll(m[3]);
  s.queue_full = std::stoll(m[4]);
  s.write_failed = std::stoll(m[5]);
  s.after_limit = std::stoll(m[6]);
  s.low_space = std::stoll(m[7]);
  s.state = m[8];
  return s;
}

class DaemonRecordTest : public testing::GeneratedDriveTest<kFrames> {
 protected:
  // Replays the drive at --rate max --once, recording into `record` unless
  // it is empty, with `config` as the configuration; the final mesh bytes.
  std::string Run(const std::string& name, const fs::path& record, const std::string& config,
                  std::string* log) const {
    const fs::path run = dir_ / name;
    fs::create_directories(run);
    std::ofstream(run / "c.yaml") << config;
    std::vector<std::string> args = testing::ReplayDaemonArgs(run, *drive_, "max");
    args.push_back("--once");
    if (!record.empty()) args.insert(args.end(), {"--record", record.string()});
    ChildProcess daemon(args, {}, run / "daemon.log");
    const std::optional<int> code = daemon.Wait(240 * kNanosPerSecond);
    *log = daemon.Log();
    EXPECT_TRUE(code.has_value() && *code == 0) << *log;
    return testing::ReadFile(run / "state" / "latest.ply");
  }
};

TEST_F(DaemonRecordTest, RecordingReplaysTwiceToTheMeshOfTheRecordingRun) {
  std::string log;
  const fs::path rec = dir_ / "rec";
  // A queue longer than the drive: the recorder cannot drop a frame however
  // slowly this machine writes, so the recording holds every frame.
  const std::string recorded_mesh = Run("record", rec, "record: {queue_frames: 64}\n", &log);
  ASSERT_FALSE(recorded_mesh.empty()) << log;
  const RecordSummary summary = ParseRecordSummary(log);
  EXPECT_EQ(summary.offered, kFrames) << log;
  EXPECT_EQ(summary.recorded, kFrames) << log;
  EXPECT_EQ(summary.state, "stopped") << log;
  EXPECT_EQ(testing::PlyFramesComment(recorded_mesh), kFrames);
  for (int i = 1; i <= 2; ++i) {
    std::string replay_log;
    const std::string mesh =
        testing::ReplayOnceAtMaxRate(rec, dir_ / ("replay" + std::to_string(i)), &replay_log);
    ASSERT_FALSE(mesh.empty()) << replay_log;
    EXPECT_EQ(testing::PlyFramesComment(mesh), kFrames) << replay_log;
    // The recorded poses are the doubles the recording core used, so even
    // the first run's map comes back, not only the replays' own.
    EXPECT_TRUE(testing::PlyWithoutComments(mesh) == testing::PlyWithoutComments(recorded_mesh))
        << "replay " << i << " of the recording differs from the recording run";
  }
  std::printf("recording of %d frames: %lld bytes, %.0f bytes a frame\n", kFrames, summary.bytes,
              static_cast<double>(summary.bytes) / kFrames);
}

TEST_F(DaemonRecordTest, FullDiskDropsAndCountsFramesAndTheMapIsUnchanged) {
  if (!kPrivateMountsError.empty()) {
    GTEST_SKIP() << "no private mount namespace (" << kPrivateMountsError
                 << "); the tmpfs is never mounted where others see it";
  }
  const fs::path disk = dir_ / "disk";
  fs::create_directories(disk);
  ASSERT_EQ(mount("tmpfs", disk.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, "size=1m"), 0)
      << strerror(errno);
  struct Unmount {
    fs::path path;
    ~Unmount() { umount2(path.c_str(), MNT_DETACH); }
  } unmount{disk};
  std::string plain_log, full_log;
  const std::string plain = Run("plain", {}, "", &plain_log);
  // Every frame reaches the writer (a queue longer than the drive), so the
  // disk, not the recorder thread's share of the CPU, decides what is lost.
  const std::string full =
      Run("full", disk / "rec", "record: {queue_frames: 64, min_free_mb: 0}\n", &full_log);
  ASSERT_FALSE(plain.empty()) << plain_log;
  ASSERT_FALSE(full.empty()) << full_log;
  // The core processed the same frames into the same map.
  EXPECT_EQ(testing::PlyFramesComment(full), testing::PlyFramesComment(plain));
  EXPECT_EQ(testing::PlyFramesComment(full), kFrames);
  EXPECT_TRUE(testing::PlyWithoutComments(full) == testing::PlyWithoutComments(plain))
      << "recording onto a full disk changed the map";
  const RecordSummary s = ParseRecordSummary(full_log);
  EXPECT_EQ(s.offered, kFrames) << full_log;
  EXPECT_GT(s.recorded, 0) << full_log;
  EXPECT_GT(s.write_failed, 0) << full_log;
  EXPECT_EQ(s.recorded + s.write_failed + s.queue_full + s.after_limit, s.offered) << full_log;
  EXPECT_LE(s.bytes, 1 << 20) << full_log;
  EXPECT_NE(full_log.find("No space left on device"), std::string::npos) << full_log;
  // The full disk left a readable recording of the frames that fitted.
  const auto dataset = OpenReplayDataset(disk / "rec");
  ASSERT_EQ(dataset->NumFrames(), static_cast<std::size_t>(s.recorded));
  EXPECT_EQ(dataset->LoadImage(dataset->NumFrames() - 1).pixels.size(),
            static_cast<std::size_t>(dataset->Intrinsics().width) * dataset->Intrinsics().height);
  std::printf(
      "1 MiB disk: %lld of %lld frames recorded (%lld bytes), %lld write failures, %lld "
      "queue full; map identical to the run without recording\n",
      s.recorded, s.offered, s.bytes, s.write_failed, s.queue_full);
}

// SIGKILL while recording (a realtime replay, so the kill lands mid-drive):
// what was written replays, at most the frame being written is lost.
TEST_F(DaemonRecordTest, KilledRecorderLeavesAReadableRecording) {
  const fs::path run = dir_ / "killed";
  fs::create_directories(run);
  std::ofstream(run / "c.yaml") << "";
  std::vector<std::string> args = testing::ReplayDaemonArgs(run, *drive_, "realtime");
  const fs::path rec = dir_ / "rec";
  args.insert(args.end(), {"--record", rec.string()});
  ChildProcess daemon(args, {}, run / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket((run / "q.sock").string(), 30 * kNanosPerSecond))
      << daemon.Log();
  // Until a few frames are in (10 Hz drive), then kill without warning.
  const TimestampNs give_up = MonotonicNowNs() + 30 * kNanosPerSecond;
  while (MonotonicNowNs() < give_up && daemon.Running()) {
    std::error_code error;
    const auto size = fs::file_size(rec / "frames.txt", error);
    if (!error && size > 3 * 300) break;  // an index line is about 300 bytes
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(daemon.Running()) << daemon.Log();
  daemon.Signal(SIGKILL);
  daemon.Wait(10 * kNanosPerSecond);
  const RecordingIndex index = ReadRecordingIndex(rec / "frames.txt");
  EXPECT_LE(index.skipped.size(), 1u);  // at most a line cut by the kill
  ASSERT_GE(index.frames.size(), 3u);
  std::string log;
  const std::string mesh = testing::ReplayOnceAtMaxRate(rec, dir_ / "replay", &log);
  ASSERT_FALSE(mesh.empty()) << log;
  EXPECT_EQ(testing::PlyFramesComment(mesh), static_cast<long long>(index.frames.size())) << log;
}

// With min_free_mb the recording stops short of filling the disk: on a
// 3 MiB tmpfs with 2 MiB kept free, frames are dropped for low space and no
// write ever fails.
TEST_F(DaemonRecordTest, MinFreeSpaceKeepsRoomOnTheDisk) {
  if (!kPrivateMountsError.empty()) {
    GTEST_SKIP() << "no private mount namespace (" << kPrivateMountsError << ")";
  }
  const fs::path disk = dir_ / "disk";
  fs::create_directories(disk);
  ASSERT_EQ(mount("tmpfs", disk.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, "size=3m"), 0)
      << strerror(errno);
  struct Unmount {
    fs::path path;
    ~Unmount() { umount2(path.c_str(), MNT_DETACH); }
  } unmount{disk};
  std::string log;
  const std::string mesh =
      Run("kept", disk / "rec", "record: {queue_frames: 64, min_free_mb: 2}\n", &log);
  ASSERT_FALSE(mesh.empty()) << log;
  EXPECT_EQ(testing::PlyFramesComment(mesh), kFrames);
  const RecordSummary s = ParseRecordSummary(log);
  EXPECT_GT(s.recorded, 0) << log;
  EXPECT_GT(s.low_space, 0) << log;
  EXPECT_EQ(s.write_failed, 0) << log;
  EXPECT_EQ(s.recorded + s.low_space, kFrames) << log;
  EXPECT_NE(log.find("less than min_free_mb 2 MiB free"), std::string::npos) << log;
  const fs::space_info space = fs::space(disk);
  EXPECT_GE(space.available + 256 * 1024, 2u << 20) << "about min_free_mb stays free";
  EXPECT_EQ(OpenReplayDataset(disk / "rec")->NumFrames(), static_cast<std::size_t>(s.recorded));
  std::printf(
      "3 MiB disk, min_free_mb 2: %lld frames recorded, %lld dropped for low space, "
      "%llu bytes left free\n",
      s.recorded, s.low_space, static_cast<unsigned long long>(space.available));
}

TEST_F(DaemonRecordTest, MaxBytesStopsTheRecordingAndMappingGoesOn) {
  std::string plain_log, limited_log;
  const std::string plain = Run("plain", {}, "", &plain_log);
  const fs::path rec = dir_ / "rec";
  const std::string limited =
      Run("limited", rec, "record: {max_bytes: 1500000, queue_frames: 64}\n", &limited_log);
  ASSERT_FALSE(plain.empty()) << plain_log;
  ASSERT_FALSE(limited.empty()) << limited_log;
  EXPECT_TRUE(testing::PlyWithoutComments(limited) == testing::PlyWithoutComments(plain));
  const RecordSummary s = ParseRecordSummary(limited_log);
  EXPECT_EQ(s.state, "limit_reached") << limited_log;
  EXPECT_GT(s.recorded, 0) << limited_log;
  EXPECT_LT(s.recorded, kFrames) << limited_log;
  EXPECT_GT(s.after_limit, 0) << limited_log;
  EXPECT_EQ(s.recorded + s.after_limit + s.queue_full, kFrames) << limited_log;
  EXPECT_LE(s.bytes, 1500000) << limited_log;
  EXPECT_NE(limited_log.find("max_bytes 1500000 reached"), std::string::npos) << limited_log;
  // What was recorded replays: the first frames of the drive.
  const auto dataset = OpenReplayDataset(rec);
  EXPECT_EQ(dataset->NumFrames(), static_cast<std::size_t>(s.recorded));
}

}  // namespace
}  // namespace edgecarve
