// The recording layout of edgecarved --record: writer and reader round trip
// (pixels, times, sequences and poses bit for bit), detection by
// OpenReplayDataset, a truncated last line, bad lines named by file:line,
// and failed writes that leave the recording readable.
#include "drivers/replay/recording.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <random>

#include "core/common/error.h"
#include "drivers/replay/replay_dataset.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

RecordingHeader Header() {
  RecordingHeader h;
  h.intrinsics = {718.856, 718.856, 607.1928, 185.2157, 64, 48};
  h.vehicle_from_camera = Rigid3d::Identity();
  h.vehicle_from_camera.linear() = RotationFromRollPitchYaw(-M_PI / 2, 0.01, -M_PI / 2);
  h.vehicle_from_camera.translation() = Eigen::Vector3d(1.1, -0.3, 1.7);
  h.origin = GeoOrigin{49.011, 8.422, 112.5, true};
  h.frame_convention = "enu";
  h.source = "/dev/video-fake0";
  return h;
}

Frame MakeFrame(int k, std::mt19937* rng) {
  Frame f;
  f.time_ns = 1700000000000000000LL + k * 200000123LL;
  f.sequence = 100 + 2 * static_cast<std::uint64_t>(k);
  f.image = GrayImage(64, 48);
  for (auto& p : f.image.pixels) p = static_cast<std::uint8_t>((*rng)() & 0xff);
  return f;
}

Rigid3d MakePose(int k) {
  Rigid3d t = Rigid3d::Identity();
  t.linear() = RotationFromRollPitchYaw(0.001 * k, -0.002 * k, 0.1 + 1.0 / 3.0 * k);
  t.translation() = Eigen::Vector3d(1.0 / 7.0 * k, 2.0e-9 * k, -3.14159 * k);
  return t;
}

bool SameBits(const Rigid3d& a, const Rigid3d& b) {
  return a.matrix() == b.matrix();  // exact, element by element
}

TEST(Recording, RoundTripIsBitExactAndDetectedAsAReplayLayout) {
  testing::TempDir dir;
  const fs::path rec = dir / "rec";
  std::mt19937 rng(7);
  std::vector<Frame> frames;
  std::uint64_t bytes = 0;
  {
    RecordingWriter writer(rec, Header(), "state_dir: /x\n");
    EXPECT_GT(writer.BytesAtStart(), 0u);
    for (int k = 0; k < 5; ++k) {
      frames.push_back(MakeFrame(k, &rng));
      std::uint64_t added = 0;
      ASSERT_EQ(writer.Append(frames.back(), MakePose(k), &added), "");
      EXPECT_GT(added, 64u * 48u / 2);  // random pixels hardly compress
      bytes += added;
    }
  }
  EXPECT_EQ(fs::file_size(rec / "frames.txt") + fs::file_size(rec / "images" / "00000000.png") +
                fs::file_size(rec / "images" / "00000001.png") +
                fs::file_size(rec / "images" / "00000002.png") +
                fs::file_size(rec / "images" / "00000003.png") +
                fs::file_size(rec / "images" / "00000004.png"),
            bytes);
  EXPECT_EQ(ReadFile(rec / "config.yaml"), "state_dir: /x\n");

  const auto dataset = OpenReplayDataset(rec);
  ASSERT_EQ(dataset->Layout(), ReplayLayout::kRecording);
  ASSERT_EQ(dataset->NumFrames(), 5u);
  const RecordingHeader h = Header();
  EXPECT_EQ(dataset->Intrinsics().fx, h.intrinsics.fx);
  EXPECT_EQ(dataset->Intrinsics().cy, h.intrinsics.cy);
  EXPECT_EQ(dataset->Intrinsics().width, 64);
  EXPECT_TRUE(SameBits(dataset->VehicleFromCamera(), h.vehicle_from_camera));
  EXPECT_EQ(dataset->Origin().latitude_deg, h.origin.latitude_deg);
  EXPECT_TRUE(dataset->Origin().valid);
  EXPECT_EQ(dataset->FrameConvention(), "enu");
  ASSERT_EQ(dataset->VehiclePoses().size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const auto i = static_cast<std::size_t>(k);
    EXPECT_EQ(dataset->FrameTime(i), frames[i].time_ns);
    EXPECT_EQ(dataset->FrameSequence(i), frames[i].sequence);
    EXPECT_EQ(dataset->LoadImage(i).pixels, frames[i].image.pixels) << k;
    EXPECT_EQ(dataset->VehiclePoses()[i].time_ns, frames[i].time_ns);
    EXPECT_TRUE(SameBits(dataset->VehiclePoses()[i].world_from_vehicle, MakePose(k))) << k;
  }
}

TEST(Recording, WithoutOriginAndInAnExistingRecordingDir) {
  testing::TempDir dir;
  RecordingHeader h = Header();
  h.origin = GeoOrigin{};
  h.frame_convention = "kitti_odometry";
  { RecordingWriter writer(dir / "rec", h, ""); }
  const RecordingHeader back = ReadRecordingHeader(dir / "rec" / "recording.txt");
  EXPECT_FALSE(back.origin.valid);
  EXPECT_EQ(back.frame_convention, "kitti_odometry");
  EXPECT_EQ(back.source, "/dev/video-fake0");
  {
    // Live sources anchored at their first fix: the origin comes later.
    RecordingWriter writer(dir / "late", h, "");
    EXPECT_EQ(writer.SetOrigin(GeoOrigin{48.2, 11.6, 520.0, true}), "");
  }
  const RecordingHeader late = ReadRecordingHeader(dir / "late" / "recording.txt");
  EXPECT_TRUE(late.origin.valid);
  EXPECT_DOUBLE_EQ(late.origin.latitude_deg, 48.2);
  EXPECT_EQ(late.frame_convention, "kitti_odometry");
  EXPECT_FALSE(std::filesystem::exists(dir / "late" / "recording.txt.new"));
  // A second recorder never writes into a recording; a restart gets dir-2.
  EXPECT_THROW(RecordingWriter(dir / "rec", h, ""), InputError);
  EXPECT_EQ(FreshRecordingDir(dir / "rec"), dir / "rec-2");
  EXPECT_EQ(FreshRecordingDir(dir / "other"), dir / "other");
}

TEST(Recording, TruncatedLastLineAndBadLinesAreSkippedWithFileLine) {
  testing::TempDir dir;
  const fs::path rec = dir / "rec";
  std::mt19937 rng(3);
  {
    RecordingWriter writer(rec, Header(), "");
    for (int k = 0; k < 4; ++k) {
      std::uint64_t added = 0;
      ASSERT_EQ(writer.Append(MakeFrame(k, &rng), MakePose(k), &added), "");
    }
  }
  std::string text = ReadFile(rec / "frames.txt");
  std::vector<std::string> lines;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t nl = text.find('\n', at);
    lines.push_back(text.substr(at, nl - at));
    at = nl + 1;
  }
  ASSERT_EQ(lines.size(), 4u);
  // Line 2 loses a pose number, a garbage line 3 is inserted, line 4 is a
  // frame from before line 1, and the last line is cut in the middle (a kill
  // mid-write).
  const std::string earlier = "1000" + lines[0].substr(lines[0].find(' '));
  std::string edited = lines[0] + "\n" + lines[1].substr(0, lines[1].rfind(' ')) + "\n" +
                       "garbage\n" + earlier + "\n" + lines[2] + "\n" +
                       lines[3].substr(0, lines[3].size() / 2);
  std::ofstream(rec / "frames.txt", std::ios::binary | std::ios::trunc) << edited;

  const RecordingIndex index = ReadRecordingIndex(rec / "frames.txt");
  ASSERT_EQ(index.frames.size(), 2u);  // lines 1 and 5
  ASSERT_EQ(index.skipped.size(), 4u);
  const std::string file = (rec / "frames.txt").string();
  EXPECT_NE(index.skipped[0].find(file + ":2: pose has 11 numbers"), std::string::npos)
      << index.skipped[0];
  EXPECT_NE(index.skipped[1].find(file + ":3: expected"), std::string::npos) << index.skipped[1];
  EXPECT_NE(index.skipped[2].find(file + ":4: time 1000 is before"), std::string::npos)
      << index.skipped[2];
  EXPECT_NE(index.skipped[3].find(file + ":6: truncated last line"), std::string::npos)
      << index.skipped[3];
  // The replay reads the same frames.
  const auto dataset = OpenReplayDataset(rec);
  EXPECT_EQ(dataset->NumFrames(), 2u);
  EXPECT_EQ(dataset->LoadImage(1).pixels.size(), 64u * 48u);
}

TEST(Recording, ParseErrorsNameTheProblem) {
  const std::string ok = "12 3 images/00000000.png 1 0 0 0 0 1 0 0 0 0 1 0";
  EXPECT_EQ(ParseRecordedFrame(ok, "f:1").time_ns, 12);
  auto message = [](const std::string& line) {
    try {
      ParseRecordedFrame(line, "f:9");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("x 3 images/a.png 1 0 0 0 0 1 0 0 0 0 1 0"), "f:9: bad time_ns 'x'");
  EXPECT_EQ(message("12 3 ../a.png 1 0 0 0 0 1 0 0 0 0 1 0"),
            "f:9: image path '../a.png' leaves the recording");
  EXPECT_EQ(message("12 3 images/a.png 1 0 0 0 0 1 0 0 0 0 1 nan"), "f:9: bad pose number 'nan'");
  EXPECT_EQ(message("12 3 images/a.png 2 0 0 0 0 1 0 0 0 0 1 0"),
            "f:9: world_from_vehicle is not a rigid transform");
}

TEST(Recording, BadHeaderIsAnInputErrorWithFileLine) {
  testing::TempDir dir;
  { RecordingWriter writer(dir / "rec", Header(), ""); }
  std::string text = ReadFile(dir / "rec" / "recording.txt");
  const std::size_t at = text.find("intrinsics:");
  text.insert(text.find('\n', at), " 5");
  std::ofstream(dir / "rec" / "recording.txt", std::ios::trunc) << text;
  try {
    OpenReplayDataset(dir / "rec");
    FAIL() << "accepted a bad header";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("recording.txt:3: 'intrinsics' has 5 numbers"),
              std::string::npos)
        << e.what();
  }
}

// A write that fails (here: images/ is not a directory any more) drops that
// frame only; the recording stays readable and later frames are stored.
TEST(Recording, FailedWriteLeavesTheRecordingReadable) {
  testing::TempDir dir;
  const fs::path rec = dir / "rec";
  std::mt19937 rng(5);
  RecordingWriter writer(rec, Header(), "");
  std::uint64_t added = 0;
  ASSERT_EQ(writer.Append(MakeFrame(0, &rng), MakePose(0), &added), "");
  fs::rename(rec / "images", rec / "images.moved");
  std::ofstream(rec / "images") << "not a directory";
  const std::string failed = writer.Append(MakeFrame(1, &rng), MakePose(1), &added);
  EXPECT_NE(failed.find("images/00000001.png: open: Not a directory"), std::string::npos) << failed;
  EXPECT_EQ(added, 0u);
  fs::remove(rec / "images");
  fs::rename(rec / "images.moved", rec / "images");
  ASSERT_EQ(writer.Append(MakeFrame(2, &rng), MakePose(2), &added), "");
  const RecordingIndex index = ReadRecordingIndex(rec / "frames.txt");
  EXPECT_TRUE(index.skipped.empty());
  ASSERT_EQ(index.frames.size(), 2u);
  EXPECT_EQ(index.frames[1].image, "images/00000001.png");
  EXPECT_EQ(index.frames[1].time_ns, MakeFrame(2, &rng).time_ns);
}

}  // namespace
}  // namespace edgecarve
