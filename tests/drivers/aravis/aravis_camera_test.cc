// AravisCamera end to end against an in-process ArvGvFakeCamera on
// 127.0.0.1: real GVCP control and GVSP streaming over loopback, both the
// packet-socket and the UDP receive path, drive frames through the fake's
// fill-pattern hook, the camera destroyed mid-stream and brought back.
//
// The whole binary moves itself into a private network namespace before
// main() (unshare(CLONE_NEWNET), then lo up), so no camera packet can reach
// a real network even if something tried to broadcast.
#include "drivers/aravis/aravis_camera.h"

#include <arv.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "core/common/options.h"
#include "tests/common/private_network.h"
#include "tests/common/test_support.h"
#include "tests/drivers/pixel/drive_frames.h"

namespace edgecarve {
namespace {

std::string g_netns_error;

const bool kPrivateNetwork = testing::EnterPrivateNetwork(&g_netns_error);

constexpr int kWidth = 320, kHeight = 240;

struct Frames {
  std::vector<std::vector<std::uint8_t>> images;
  std::atomic<std::uint64_t> served{0};
};

void Fill(ArvBuffer* b, void* data, guint32, guint32, ArvPixelFormat fmt) {
  auto* fr = static_cast<Frames*>(data);
  if (fmt != ARV_PIXEL_FORMAT_MONO_8 || arv_buffer_get_image_width(b) != kWidth ||
      arv_buffer_get_image_height(b) != kHeight) {
    return;
  }
  auto* dst = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(b, nullptr)));
  const auto& src = fr->images[fr->served++ % fr->images.size()];
  std::memcpy(dst, src.data(), src.size());
}

class AravisCameraTest : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    if (!kPrivateNetwork) {
      GTEST_SKIP() << "no private network namespace (" << g_netns_error
                   << "); GigE tests never run on the host network";
    }
    arv_disable_interface("USB3Vision");
    frames_.images = edgecarve::testing::DriveFrames(dir_.path(), kWidth, kHeight, 3, &source_);
    RecordProperty("frames", source_);
    StartFake();
    options_.camera = "Aravis-Fake-GVTEST@127.0.0.1";
    options_.width = kWidth;
    options_.height = kHeight;
    options_.frame_rate_hz = 50;
    options_.buffer_count = 4;
    options_.packet_socket = GetParam();
    options_.reconnect.initial_ns = 200 * kNanosPerMilli;
    options_.reconnect.max_ns = kNanosPerSecond;
  }
  void TearDown() override { StopFake(); }
  void StartFake() {
    fake_ = arv_gv_fake_camera_new("127.0.0.1", "GVTEST");
    ASSERT_TRUE(arv_gv_fake_camera_is_running(fake_));
    arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(fake_), Fill, &frames_);
  }
  void StopFake() {
    if (fake_ != nullptr) g_object_unref(fake_);
    fake_ = nullptr;
  }
  int Match(const Frame& f) const {
    for (std::size_t i = 0; i < frames_.images.size(); ++i)
      if (f.image.pixels == frames_.images[i]) return static_cast<int>(i);
    return -1;
  }

  edgecarve::testing::TempDir dir_;
  std::string source_;
  Frames frames_;
  ArvGvFakeCamera* fake_ = nullptr;
  AravisOptions options_;
};

TEST_P(AravisCameraTest, StreamsDriveFramesAndRecoversWhenTheCameraReturns) {
  AravisCamera cam(options_);
  ASSERT_EQ(cam.Open(), "");
  ASSERT_EQ(cam.Configure(), "");
  EXPECT_EQ(cam.Format(), PixelFormat::kGrey8);
  EXPECT_EQ(cam.Width(), kWidth);
  ASSERT_EQ(cam.Start(), "");
  Frame f;
  int previous = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_EQ(cam.Read(&f, 3 * kNanosPerSecond), ReadStatus::kOk) << i;
    const int m = Match(f);
    ASSERT_GE(m, 0) << "frame " << i << " is not one of the drive frames";
    if (previous >= 0 && cam.Stats().dropped_frames.load() == 0) {
      EXPECT_EQ(m, (previous + 1) % 3);
    }
    previous = m;
    EXPECT_LT(std::abs(f.time_ns - RealtimeNowNs()), kNanosPerSecond);
  }
  // The plain UDP path can lose a packet on a loaded host; such frames are
  // counted and skipped (never delivered), which is what matters here.
  EXPECT_LE(cam.Stats().incomplete_frames.load(), 2u);

  StopFake();  // the camera dies mid-stream
  ReadStatus st = ReadStatus::kOk;
  TimestampNs t0 = MonotonicNowNs();
  while (st != ReadStatus::kLost && MonotonicNowNs() - t0 < 20 * kNanosPerSecond) {
    st = cam.Read(&f, 500 * kNanosPerMilli);
  }
  ASSERT_EQ(st, ReadStatus::kLost);
  EXPECT_EQ(cam.Read(&f, 300 * kNanosPerMilli), ReadStatus::kTimeout);  // still gone
  StartFake();
  t0 = MonotonicNowNs();
  st = ReadStatus::kTimeout;
  while (st != ReadStatus::kOk && MonotonicNowNs() - t0 < 20 * kNanosPerSecond) {
    st = cam.Read(&f, 500 * kNanosPerMilli);
  }
  ASSERT_EQ(st, ReadStatus::kOk);
  EXPECT_GE(Match(f), 0);
  EXPECT_EQ(cam.Counters().reconnects.load(), 1u);
  EXPECT_GE(cam.Counters().device_errors.load(), 2u);
  cam.Stop();
}

INSTANTIATE_TEST_SUITE_P(ReceivePaths, AravisCameraTest, ::testing::Values(true, false),
                         [](const auto& param_info) {
                           return std::string(param_info.param ? "PacketSocket" : "UdpFallback");
                         });

class AravisErrorsTest : public AravisCameraTest {};

TEST_P(AravisErrorsTest, IdentityAbsenceAndTinySocketBuffers) {
  options_.camera = "Other-Model-123@127.0.0.1";
  AravisCamera wrong(options_);
  EXPECT_EQ(wrong.Open(),
            "gige:Other-Model-123@127.0.0.1: the camera at 127.0.0.1 is Aravis-Fake-GVTEST, not "
            "Other-Model-123");
  {
    options_.camera = "GVTEST@127.0.0.1";  // the serial alone is enough
    AravisCamera by_serial(options_);
    EXPECT_EQ(by_serial.Open(), "");
  }  // releases the control channel, which a camera grants to one client
  options_.camera = "127.0.0.2";
  AravisCamera absent(options_);
  EXPECT_NE(absent.Open().find("gige:127.0.0.2: cannot connect"), std::string::npos);
  options_.camera = "Aravis-Fake-GVTEST";
  EXPECT_NE(CheckMessage(options_).find("broadcast"), std::string::npos);

  // UDP with a receive buffer far below one frame: packets are lost and
  // frames arrive incomplete; they are counted and skipped, never delivered.
  options_.camera = "127.0.0.1";
  options_.packet_socket = false;
  options_.socket_buffer_bytes = 4096;
  options_.width = 1024;
  options_.height = 1024;
  options_.frame_rate_hz = 100;
  AravisCamera lossy(options_);
  ASSERT_EQ(lossy.Open(), "");
  ASSERT_EQ(lossy.Configure(), "");
  ASSERT_EQ(lossy.Start(), "");
  Frame f;
  const TimestampNs t0 = MonotonicNowNs();
  while (MonotonicNowNs() - t0 < 2 * kNanosPerSecond &&
         lossy.Stats().incomplete_frames.load() == 0) {
    lossy.Read(&f, 200 * kNanosPerMilli);
  }
  EXPECT_GT(lossy.Stats().incomplete_frames.load(), 0u);
  EXPECT_GT(lossy.Stats().missing_packets.load(), 0u);
  EXPECT_EQ(lossy.Counters().bad_input.load(), lossy.Stats().incomplete_frames.load());
}

INSTANTIATE_TEST_SUITE_P(Udp, AravisErrorsTest, ::testing::Values(false));

}  // namespace
}  // namespace edgecarve
