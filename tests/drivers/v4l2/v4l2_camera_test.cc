// The V4L2 capture state machine against a C++ fake device.
#include "drivers/v4l2/v4l2_camera.h"

#include <gtest/gtest.h>

#include <ctime>

#include "core/common/options.h"
#include "tests/drivers/v4l2/fake_v4l2_io.h"

namespace edgecarve {
namespace {

using testing::FakeV4l2Io;

class V4l2CameraTest : public ::testing::Test {
 protected:
  V4l2CameraTest() {
    options_.device = "/dev/fake0";
    options_.width = 8;
    options_.height = 4;
    options_.reconnect.initial_ns = 10 * kNanosPerMilli;
    options_.reconnect.max_ns = 40 * kNanosPerMilli;
    io_ = std::make_shared<FakeV4l2Io>();
    io_->offered = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
  }
  std::unique_ptr<V4l2Camera> Streaming() {
    auto cam = std::make_unique<V4l2Camera>(options_, io_);
    EXPECT_EQ(cam->Open(), "");
    EXPECT_EQ(cam->Configure(), "");
    EXPECT_EQ(cam->Start(), "");
    return cam;
  }
  // A YUYV frame whose luma is base + x + 10 y.
  FakeV4l2Io::PendingFrame Yuyv(int base, std::uint32_t seq) const {
    FakeV4l2Io::PendingFrame f;
    for (int y = 0; y < options_.height; ++y)
      for (int x = 0; x < options_.width; ++x) {
        f.data.push_back(static_cast<std::uint8_t>(base + x + 10 * y));
        f.data.push_back(128);
      }
    f.sequence = seq;
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    f.timestamp.tv_sec = ts.tv_sec;
    f.timestamp.tv_usec = ts.tv_nsec / 1000;
    return f;
  }

  V4l2Options options_;
  std::shared_ptr<FakeV4l2Io> io_;
};

TEST_F(V4l2CameraTest, NegotiatesAndStreamsWithCommonClockTimestamps) {
  auto cam = Streaming();
  EXPECT_EQ(cam->Format(), PixelFormat::kYuyv);  // GREY not offered, YUYV before MJPEG
  EXPECT_EQ(cam->BufferCount(), 4);
  EXPECT_EQ(io_->mapped, 4);
  EXPECT_EQ(io_->Count(VIDIOC_S_PARM), 1);
  const TimestampNs before = RealtimeNowNs();
  io_->frames.push_back(Yuyv(0, 0));
  io_->frames.push_back(Yuyv(50, 1));
  Frame f;
  ASSERT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_EQ(f.image.width, 8);
  EXPECT_EQ(f.image.at(3, 2), 23);
  // Monotonic driver time moved onto CLOCK_REALTIME (microsecond resolution).
  EXPECT_GE(f.time_ns, before - 2 * kNanosPerMilli);
  EXPECT_LE(f.time_ns, RealtimeNowNs());
  ASSERT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_EQ(f.image.at(0, 0), 50);
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(cam->Read(&f, 20 * kNanosPerMilli), ReadStatus::kTimeout);
  EXPECT_EQ(cam->Counters().delivered.load(), 2u);
  cam->Stop();
  EXPECT_EQ(io_->Count(VIDIOC_STREAMOFF), 1);
  EXPECT_EQ(cam->Start(), "");  // restart after stop
  cam.reset();
  EXPECT_EQ(io_->mapped, 0);
  EXPECT_EQ(io_->open_fds, 0);
  EXPECT_EQ(io_->Count(VIDIOC_REQBUFS), 2);  // allocate + free
}

TEST_F(V4l2CameraTest, FallsBackWhenTheDriverSubstitutesAFormat) {
  io_->offered = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV};
  io_->substitute[V4L2_PIX_FMT_GREY] = V4L2_PIX_FMT_YUYV;
  auto cam = Streaming();
  EXPECT_EQ(cam->Format(), PixelFormat::kYuyv);
  EXPECT_EQ(io_->Count(VIDIOC_S_FMT), 2);
}

TEST_F(V4l2CameraTest, NegotiationFailuresAreExplained) {
  io_->offered = {V4L2_PIX_FMT_RGB24};
  V4l2Camera cam(options_, io_);
  ASSERT_EQ(cam.Open(), "");
  EXPECT_EQ(cam.Configure(), "/dev/fake0: no preferred pixel format accepted; device offers RGB3");
  io_->offered = {V4L2_PIX_FMT_YUYV};
  io_->device_width = 6;
  io_->device_height = 4;
  V4l2Camera sized(options_, io_);
  ASSERT_EQ(sized.Open(), "");
  EXPECT_NE(sized.Configure().find("asked for 8x4 YUYV, the driver offers 6x4"), std::string::npos);
  options_.accept_other_size = true;
  V4l2Camera accepting(options_, io_);
  ASSERT_EQ(accepting.Open(), "");
  ASSERT_EQ(accepting.Configure(), "");
  EXPECT_EQ(accepting.Width(), 6);
}

TEST_F(V4l2CameraTest, IoctlFailuresNameDeviceAndErrno) {
  io_->fail[VIDIOC_REQBUFS] = EBUSY;
  V4l2Camera cam(options_, io_);
  ASSERT_EQ(cam.Open(), "");
  EXPECT_EQ(cam.Configure(), "/dev/fake0: VIDIOC_REQBUFS: Device or resource busy (errno 16)");
  io_->fail.clear();
  io_->fail[VIDIOC_QUERYCAP] = ENOTTY;
  V4l2Camera notv4l2(options_, io_);
  EXPECT_EQ(notv4l2.Open(),
            "/dev/fake0: VIDIOC_QUERYCAP: Inappropriate ioctl for device (errno 25)");
  io_->fail.clear();
  io_->fail[VIDIOC_STREAMON] = EIO;
  V4l2Camera nostream(options_, io_);
  ASSERT_EQ(nostream.Open(), "");
  ASSERT_EQ(nostream.Configure(), "");
  EXPECT_EQ(nostream.Start(), "/dev/fake0: VIDIOC_STREAMON: Input/output error (errno 5)");
  io_->fail.clear();
  io_->absent_opens = 1;
  V4l2Camera absent(options_, io_);
  EXPECT_EQ(absent.Open(), "/dev/fake0: open: No such file or directory (errno 2)");
  io_->capture_caps = false;
  V4l2Camera output(options_, io_);
  EXPECT_EQ(output.Open(), "/dev/fake0: not a streaming video capture device");
}

TEST_F(V4l2CameraTest, TooFewBuffersRefused) {
  io_->max_buffers = 2;
  V4l2Camera cam(options_, io_);
  ASSERT_EQ(cam.Open(), "");
  EXPECT_EQ(cam.Configure(), "/dev/fake0: driver granted only 2 mmap buffers, need at least 4");
  options_.buffer_count = 3;
  EXPECT_NE(CheckMessage(options_), "");
}

TEST_F(V4l2CameraTest, ErrorBuffersGapsAndWrongSizesCountedNotFatal) {
  auto cam = Streaming();
  io_->frames.push_back(Yuyv(0, 0));
  auto bad = Yuyv(10, 1);
  bad.flags |= V4L2_BUF_FLAG_ERROR;
  io_->frames.push_back(bad);
  auto short_frame = Yuyv(20, 2);
  short_frame.data.resize(20);
  io_->frames.push_back(short_frame);
  io_->frames.push_back(Yuyv(30, 6));  // sequences 3..5 dropped by the driver
  Frame f;
  ASSERT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  ASSERT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_EQ(f.image.at(0, 0), 30);
  EXPECT_EQ(f.sequence, 6u);
  EXPECT_EQ(cam->Stats().error_buffers.load(), 1u);
  EXPECT_EQ(cam->Stats().conversion_errors.load(), 1u);
  EXPECT_EQ(cam->Stats().dropped_frames.load(), 3u);
  EXPECT_EQ(cam->Counters().bad_input.load(), 2u);
  EXPECT_EQ(io_->Count(VIDIOC_QBUF), 4 + 4);  // every buffer went back
}

TEST_F(V4l2CameraTest, CallsOutOfOrderFailCleanly) {
  V4l2Camera cam(options_, io_);
  EXPECT_NE(cam.Configure(), "");
  EXPECT_NE(cam.Start(), "");
  Frame f;
  EXPECT_EQ(cam.Read(&f, 0), ReadStatus::kLost);
  ASSERT_EQ(cam.Open(), "");
  EXPECT_NE(cam.Open(), "");
  EXPECT_NE(cam.Start(), "");
}

TEST_F(V4l2CameraTest, InterruptedPollRetried) {
  auto cam = Streaming();
  io_->poll_eintr = 3;
  io_->frames.push_back(Yuyv(0, 0));
  Frame f;
  EXPECT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
}

TEST_F(V4l2CameraTest, VanishingCameraReconnectsWithBackoff) {
  auto cam = Streaming();
  io_->frames.push_back(Yuyv(0, 0));
  Frame f;
  ASSERT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  io_->vanished = true;   // unplugged
  io_->absent_opens = 2;  // and not back for two attempts
  EXPECT_EQ(cam->Read(&f, 100 * kNanosPerMilli), ReadStatus::kLost);
  EXPECT_EQ(io_->open_fds, 0);
  EXPECT_EQ(io_->mapped, 0);
  // 10 ms, then 20 ms, then 40 ms back-off: the third attempt succeeds.
  io_->frames.push_back(Yuyv(77, 0));
  ReadStatus st = ReadStatus::kTimeout;
  const TimestampNs t0 = MonotonicNowNs();
  for (int i = 0; i < 50 && st != ReadStatus::kOk; ++i) st = cam->Read(&f, 10 * kNanosPerMilli);
  ASSERT_EQ(st, ReadStatus::kOk);
  EXPECT_GE(MonotonicNowNs() - t0, 60 * kNanosPerMilli);
  EXPECT_EQ(f.image.at(0, 0), 77);
  EXPECT_EQ(cam->Counters().reconnects.load(), 1u);
  EXPECT_EQ(cam->Counters().device_errors.load(), 3u);  // the loss + two failed opens
  EXPECT_EQ(io_->open_fds, 1);
}

TEST(V4l2FourCcTest, RoundTrip) {
  for (PixelFormat f :
       {PixelFormat::kGrey8, PixelFormat::kYuyv, PixelFormat::kBayerRggb8, PixelFormat::kBayerBggr8,
        PixelFormat::kBayerGrbg8, PixelFormat::kBayerGbrg8, PixelFormat::kMjpeg}) {
    PixelFormat back;
    ASSERT_TRUE(PixelFormatFromFourCc(V4l2FourCc(f), &back));
    EXPECT_EQ(back, f);
  }
  EXPECT_EQ(FourCcText(V4L2_PIX_FMT_YUYV), "YUYV");
}

}  // namespace
}  // namespace edgecarve
