// V4L2 capture camera: mmap streaming with >= 4 buffers, poll with a
// timeout, format negotiation over a preference list, conversion to grey
// (drivers/pixel), driver timestamps moved to the common clock, and
// reconnection with back-off after the device is lost.
//
// Lifecycle (CameraSource): Open (open + QUERYCAP) -> Configure (ENUM_FMT,
// S_FMT, S_PARM, REQBUFS, QUERYBUF, mmap) -> Start (QBUF all, STREAMON) ->
// Read* -> Stop (STREAMOFF) -> Start ... Destruction releases everything.
// Every failing ioctl is reported as "<device>: VIDIOC_X: <errno text>".
//
// Loss: when DQBUF/poll report the device gone (ENODEV, EIO, POLLERR), Read
// returns kLost once and releases the device; later Read calls re-open,
// re-configure and restart it when the back-off is due (kTimeout until
// then), counting device_errors per failed attempt and reconnects per
// success. Calling Stop/Open/Configure/Start yourself works as well.
//
// Threading: one owning thread; Counters()/Stats() from any thread.
#pragma once

#include <linux/videodev2.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "core/common/options.h"
#include "drivers/interface/backoff.h"
#include "drivers/interface/camera_source.h"
#include "drivers/pixel/pixel_format.h"
#include "drivers/v4l2/v4l2_io.h"

namespace edgecarve {

struct V4l2Options {
  std::string device = "/dev/video0";
  int width = 640;  // requested size, pixels
  int height = 480;
  double frame_rate_hz = 30.0;  // requested through S_PARM; 0 = driver default
  // Negotiation order; the first one the device lists (ENUM_FMT) and accepts wins.
  std::vector<PixelFormat> preferred_formats = {PixelFormat::kGrey8, PixelFormat::kYuyv,
                                                PixelFormat::kMjpeg};
  bool accept_other_size = false;  // take the driver's adjusted size instead of failing
  int buffer_count = 4;            // mmap buffers requested, >= 4
  BackoffOptions reconnect;

  void Check() const;  // throws OptionError
};

// The configurable fields (preferred_formats and reconnect keep their defaults).
void VisitOptions(OptionVisitor& v, V4l2Options& o);

struct V4l2Stats {
  std::atomic<std::uint64_t> dropped_frames{0};     // gaps in the buffer sequence numbers
  std::atomic<std::uint64_t> error_buffers{0};      // V4L2_BUF_FLAG_ERROR
  std::atomic<std::uint64_t> conversion_errors{0};  // wrong size, corrupt JPEG
};

class V4l2Camera final : public CameraSource {
 public:
  V4l2Camera(const V4l2Options& options, std::shared_ptr<V4l2Io> io = SystemV4l2Io());
  ~V4l2Camera() override;

  std::string Name() const override { return options_.device; }
  std::string Open() override;
  std::string Configure() override;
  std::string Start() override;
  void Stop() override;
  ReadStatus Read(Frame* frame, DurationNs timeout_ns) override;

  // Negotiated format, valid after Configure().
  PixelFormat Format() const { return format_; }
  int Width() const { return width_; }
  int Height() const { return height_; }
  int BufferCount() const { return static_cast<int>(buffers_.size()); }
  const V4l2Stats& Stats() const { return stats_; }
  std::vector<std::pair<const char*, std::uint64_t>> DriverCounters() const override;

 private:
  enum class State { kClosed, kOpen, kConfigured, kStreaming, kLost };
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };

  std::string IoctlError(const char* name) const;
  int Xioctl(unsigned long request, void* arg);
  void ReleaseBuffers();
  void CloseDevice();
  void MarkLost(const std::string& why);
  bool TryReconnect();
  ReadStatus Dequeue(Frame* frame);

  V4l2Options options_;
  std::shared_ptr<V4l2Io> io_;
  int fd_ = -1;
  State state_ = State::kClosed;
  State lost_target_ = State::kClosed;  // how far to bring the device back
  PixelFormat format_ = PixelFormat::kGrey8;
  int width_ = 0, height_ = 0, stride_ = 0;
  std::vector<Buffer> buffers_;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  Backoff backoff_;
  V4l2Stats stats_;
};

// V4L2 fourcc of a pixel format (V4L2_PIX_FMT_GREY, _YUYV, _SRGGB8, ...,
// _MJPEG), 0 for none; and back.
std::uint32_t V4l2FourCc(PixelFormat format);
bool PixelFormatFromFourCc(std::uint32_t fourcc, PixelFormat* format);
std::string FourCcText(std::uint32_t fourcc);

}  // namespace edgecarve
