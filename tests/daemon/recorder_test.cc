// The recorder's full policy: a blocked disk makes frames drop (counted)
// while Offer() keeps returning; failed writes are counted and later frames
// still stored; max_bytes stops the recording; what was queued at Finish()
// is written. Sinks stand in for the disk.
#include "daemon/recorder.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

Frame MakeFrame(std::uint64_t k) {
  Frame f;
  f.time_ns = 1000 + static_cast<TimestampNs>(k) * 100;
  f.sequence = k;
  f.image = GrayImage(8, 4);
  for (std::size_t i = 0; i < f.image.pixels.size(); ++i) {
    f.image.pixels[i] = static_cast<std::uint8_t>(k * 7 + i);
  }
  return f;
}

Rigid3d Pose(std::uint64_t k) {
  Rigid3d t = Rigid3d::Identity();
  t.translation() = Eigen::Vector3d(static_cast<double>(k), 0.5, -1.0);
  return t;
}

// Keeps what it is given; can hold every call until released, fail chosen
// frames, and reports a fixed size per frame.
class FakeSink final : public FrameRecordSink {
 public:
  std::string Append(const Frame& frame, const Rigid3d& pose, std::uint64_t* bytes) override {
    std::unique_lock<std::mutex> lock(mutex);
    ++entered;
    changed.notify_all();
    changed.wait(lock, [this] { return !hold; });
    *bytes = 0;
    if (fail_sequences.count(frame.sequence) != 0) return "test: write: No space left on device";
    frames.push_back(frame);
    poses.push_back(pose);
    *bytes = bytes_per_frame;
    return {};
  }
  std::string AppendLines(RawLog log, const std::string& text, std::uint64_t* bytes) override {
    std::lock_guard<std::mutex> lock(mutex);
    *bytes = 0;
    if (fail_lines) return "test: write: No space left on device";
    (log == RawLog::kCan ? can : gnss) += text;
    *bytes = text.size();
    return {};
  }
  std::optional<std::uint64_t> FreeBytes() const override { return free_bytes.load(); }
  std::string SetOrigin(const GeoOrigin& o) override {
    std::lock_guard<std::mutex> lock(mutex);
    origin = o;
    frames_before_origin = frames.size();
    return {};
  }
  void WaitEntered(int n) {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait(lock, [&] { return entered >= n; });
  }
  void Release() {
    std::lock_guard<std::mutex> lock(mutex);
    hold = false;
    changed.notify_all();
  }

  std::mutex mutex;
  std::condition_variable changed;
  bool hold = false;
  int entered = 0;
  std::set<std::uint64_t> fail_sequences;
  std::uint64_t bytes_per_frame = 1000;
  std::vector<Frame> frames;
  std::vector<Rigid3d> poses;
  bool fail_lines = false;
  std::atomic<std::uint64_t> free_bytes{std::uint64_t{1} << 40};
  std::string can, gnss;
  std::optional<GeoOrigin> origin;
  std::size_t frames_before_origin = 0;
};

RecordOptions Options(int queue_frames, std::int64_t max_bytes) {
  RecordOptions o;
  o.dir = "test";
  o.min_free_mb = 0;
  o.queue_frames = queue_frames;
  o.max_bytes = max_bytes;
  return o;
}

TEST(Recorder, BlockedDiskDropsFramesAndOfferNeverWaits) {
  auto owned = std::make_unique<FakeSink>();
  FakeSink* sink = owned.get();
  sink->hold = true;
  Recorder recorder(Options(4, 0), std::move(owned), 0, "test");
  recorder.Start();
  recorder.Offer(MakeFrame(0), Pose(0));
  sink->WaitEntered(1);  // the recorder thread is stuck writing frame 0
  // The disk stays blocked while the core offers 99 more frames: were
  // Offer() to wait for room, this loop would never end.
  for (std::uint64_t k = 1; k < 100; ++k) recorder.Offer(MakeFrame(k), Pose(k));
  const RecordCounters& c = recorder.Counters();
  EXPECT_EQ(c.offered.load(), 100u);
  EXPECT_EQ(c.queue_depth.load(), 4u);
  EXPECT_EQ(c.dropped_queue_full.load(), 95u);
  EXPECT_EQ(c.recorded.load(), 0u);
  sink->Release();
  recorder.Finish();  // the queued frames are written
  EXPECT_EQ(c.recorded.load(), 5u);
  EXPECT_EQ(c.queue_depth.load(), 0u);
  EXPECT_EQ(c.bytes.load(), 5000u);
  ASSERT_EQ(sink->frames.size(), 5u);
  for (std::uint64_t k = 0; k < 5; ++k) {  // the oldest frames, copied exactly
    EXPECT_EQ(sink->frames[k].sequence, k);
    EXPECT_EQ(sink->frames[k].time_ns, MakeFrame(k).time_ns);
    EXPECT_EQ(sink->frames[k].image.pixels, MakeFrame(k).image.pixels);
    EXPECT_EQ(sink->poses[k].matrix(), Pose(k).matrix());
  }
  const nlohmann::json json = recorder.Json();
  EXPECT_EQ(json["dropped_queue_full"], 95);
  EXPECT_EQ(json["recorded"], 5);
  EXPECT_EQ(json["state"], "stopped");
}

TEST(Recorder, FailedWritesAreCountedAndLaterFramesStored) {
  auto owned = std::make_unique<FakeSink>();
  FakeSink* sink = owned.get();
  sink->fail_sequences = {2, 3, 7};
  Recorder recorder(Options(64, 0), std::move(owned), 0, "test");
  recorder.Start();
  for (std::uint64_t k = 0; k < 10; ++k) recorder.Offer(MakeFrame(k), Pose(k));
  recorder.Finish();
  const RecordCounters& c = recorder.Counters();
  EXPECT_EQ(c.dropped_write_failed.load(), 3u);
  EXPECT_EQ(c.recorded.load(), 7u);
  EXPECT_EQ(c.dropped_queue_full.load(), 0u);
  ASSERT_EQ(sink->frames.size(), 7u);
  EXPECT_EQ(sink->frames[2].sequence, 4u);
}

TEST(Recorder, MaxBytesStopsTheRecordingBeforeItPassesTheLimit) {
  auto owned = std::make_unique<FakeSink>();
  FakeSink* sink = owned.get();
  // 500 bytes of header, 1000 a frame: frames 1-3 fit in 3600, a fourth would not.
  Recorder recorder(Options(64, 3600), std::move(owned), 500, "test");
  recorder.Start();
  for (std::uint64_t k = 0; k < 10; ++k) recorder.Offer(MakeFrame(k), Pose(k));
  recorder.Finish();
  const RecordCounters& c = recorder.Counters();
  EXPECT_EQ(c.recorded.load(), 3u);
  EXPECT_EQ(c.bytes.load(), 3500u);
  EXPECT_EQ(c.dropped_after_limit.load(), 7u);
  EXPECT_EQ(sink->frames.size(), 3u);
  EXPECT_STREQ(recorder.State(), "limit_reached");
  recorder.Offer(MakeFrame(11), Pose(11));  // after the limit: counted, not queued
  EXPECT_EQ(c.dropped_after_limit.load(), 8u);
}

// Raw lines from the pose thread go to their logs in order, bounded by
// queue_lines while the disk is blocked; failed batches are counted.
TEST(Recorder, RawLinesAreWrittenInOrderAndDroppedWhenTheirQueueIsFull) {
  auto owned = std::make_unique<FakeSink>();
  FakeSink* sink = owned.get();
  sink->hold = true;
  RecordOptions options = Options(4, 0);
  options.queue_lines = 16;
  Recorder recorder(options, std::move(owned), 0, "test");
  recorder.Start();
  recorder.Offer(MakeFrame(0), Pose(0));
  sink->WaitEntered(1);  // the recorder thread is stuck writing frame 0
  std::string expected_can, expected_gnss;
  for (int i = 0; i < 30; ++i) {  // 16 fit, 14 are dropped
    const std::string can =
        "(1.0000" + std::to_string(i % 10) + "0) can0 1A0#0" + std::to_string(i % 10) + "\n";
    const std::string gnss = "$GPGGA," + std::to_string(i) + "\n";
    recorder.OfferLine(i % 2 == 0 ? RawLog::kCan : RawLog::kGnss, i % 2 == 0 ? can : gnss);
    if (i < 16) (i % 2 == 0 ? expected_can : expected_gnss) += i % 2 == 0 ? can : gnss;
  }
  EXPECT_EQ(recorder.Counters().lines_dropped.load(), 14u);
  sink->Release();
  recorder.Finish();
  EXPECT_EQ(recorder.Counters().lines_recorded.load(), 16u);
  EXPECT_EQ(sink->can, expected_can);
  EXPECT_EQ(sink->gnss, expected_gnss);
  EXPECT_EQ(recorder.Counters().bytes.load(), 1000u + expected_can.size() + expected_gnss.size());

  auto failing = std::make_unique<FakeSink>();
  failing->fail_lines = true;
  Recorder broken(Options(4, 0), std::move(failing), 0, "test");
  broken.Start();
  for (int i = 0; i < 5; ++i) broken.OfferLine(RawLog::kCan, "(1.000000) can0 1A0#00\n");
  broken.Finish();
  EXPECT_EQ(broken.Counters().lines_dropped.load(), 5u);
  EXPECT_EQ(broken.Counters().lines_recorded.load(), 0u);
}

// Below min_free_mb nothing is recorded (counted); when space comes back,
// recording goes on.
TEST(Recorder, LowDiskSpacePausesTheRecording) {
  auto owned = std::make_unique<FakeSink>();
  FakeSink* sink = owned.get();
  RecordOptions options = Options(64, 0);
  options.min_free_mb = 100;
  sink->free_bytes = 99ull << 20;
  Recorder recorder(options, std::move(owned), 0, "test");
  recorder.Start();
  for (std::uint64_t k = 0; k < 5; ++k) recorder.Offer(MakeFrame(k), Pose(k));
  recorder.OfferLine(RawLog::kCan, "(1.000000) can0 1A0#00\n");
  while (recorder.Counters().dropped_low_space.load() + recorder.Counters().lines_dropped.load() <
         6) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  sink->free_bytes = 100ull << 20;
  for (std::uint64_t k = 5; k < 8; ++k) recorder.Offer(MakeFrame(k), Pose(k));
  recorder.Finish();
  EXPECT_EQ(recorder.Counters().dropped_low_space.load(), 5u);
  EXPECT_EQ(recorder.Counters().lines_dropped.load(), 1u);
  EXPECT_EQ(recorder.Counters().recorded.load(), 3u);
  ASSERT_EQ(sink->frames.size(), 3u);
  EXPECT_EQ(sink->frames[0].sequence, 5u);
  EXPECT_STREQ(recorder.State(), "stopped");
}

// The origin learnt at the first fix reaches the recording before the
// frames offered after it.
TEST(Recorder, AnOriginLearntLaterIsStoredBeforeTheNextFrames) {
  auto owned = std::make_unique<FakeSink>();
  FakeSink* sink = owned.get();
  Recorder recorder(Options(64, 0), std::move(owned), 0, "test");
  recorder.Start();
  recorder.SetOrigin(GeoOrigin{48.2, 11.6, 520.0, true});
  for (std::uint64_t k = 0; k < 5; ++k) recorder.Offer(MakeFrame(k), Pose(k));
  recorder.Finish();
  ASSERT_TRUE(sink->origin.has_value());
  EXPECT_DOUBLE_EQ(sink->origin->longitude_deg, 11.6);
  EXPECT_EQ(sink->frames_before_origin, 0U);
  EXPECT_EQ(sink->frames.size(), 5U);
}

TEST(Recorder, OptionsAreChecked) {
  RecordOptions o;
  o.queue_frames = 0;
  EXPECT_THROW(o.Check(), OptionError);
  o = RecordOptions();
  o.max_bytes = -1;
  EXPECT_THROW(o.Check(), OptionError);
  o = RecordOptions();
  o.png_compression = 10;
  EXPECT_THROW(o.Check(), OptionError);
  o = RecordOptions();
  o.queue_lines = 8;
  EXPECT_THROW(o.Check(), OptionError);
  o = RecordOptions();
  o.min_free_mb = -1;
  EXPECT_THROW(o.Check(), OptionError);
  EXPECT_NO_THROW(RecordOptions().Check());
}

}  // namespace
}  // namespace edgecarve
