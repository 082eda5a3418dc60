#include "drivers/v4l2/v4l2_camera.h"

#include <fcntl.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {
namespace {

constexpr int kMinBuffers = 4;
constexpr std::uint64_t kMaxLoggedFrameErrors = 20;

struct FourCcEntry {
  PixelFormat format;
  std::uint32_t fourcc;
};
constexpr FourCcEntry kFourCcs[] = {
    {PixelFormat::kGrey8, V4L2_PIX_FMT_GREY},
    {PixelFormat::kYuyv, V4L2_PIX_FMT_YUYV},
    {PixelFormat::kBayerRggb8, V4L2_PIX_FMT_SRGGB8},
    {PixelFormat::kBayerBggr8, V4L2_PIX_FMT_SBGGR8},
    {PixelFormat::kBayerGrbg8, V4L2_PIX_FMT_SGRBG8},
    {PixelFormat::kBayerGbrg8, V4L2_PIX_FMT_SGBRG8},
    {PixelFormat::kMjpeg, V4L2_PIX_FMT_MJPEG},
};

}  // namespace

std::uint32_t V4l2FourCc(PixelFormat format) {
  for (const auto& e : kFourCcs)
    if (e.format == format) return e.fourcc;
  return 0;
}

bool PixelFormatFromFourCc(std::uint32_t fourcc, PixelFormat* format) {
  for (const auto& e : kFourCcs) {
    if (e.fourcc == fourcc) {
      *format = e.format;
      return true;
    }
  }
  // Cameras label plain JPEG streams either way.
  if (fourcc == V4L2_PIX_FMT_JPEG) {
    *format = PixelFormat::kMjpeg;
    return true;
  }
  return false;
}

std::string FourCcText(std::uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xFF);
    s[i] = (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

void VisitOptions(OptionVisitor& v, V4l2Options& o) {
  v.Field("device", o.device);
  v.Field("width", o.width);
  v.Field("height", o.height);
  v.Field("frame_rate_hz", o.frame_rate_hz);
  v.Field("accept_other_size", o.accept_other_size);
  v.Field("buffer_count", o.buffer_count);
}

std::vector<std::pair<const char*, std::uint64_t>> V4l2Camera::DriverCounters() const {
  return {{"dropped_frames", stats_.dropped_frames.load()},
          {"error_buffers", stats_.error_buffers.load()},
          {"conversion_errors", stats_.conversion_errors.load()}};
}

void V4l2Options::Check() const {
  if (device.empty()) throw BadOption("device", device, "must name the capture device");
  if (width <= 0 || width > 16384) throw BadOption("width", width, "must be in 1..16384");
  if (height <= 0 || height > 16384) throw BadOption("height", height, "must be in 1..16384");
  if (!(frame_rate_hz >= 0) || frame_rate_hz > 1000)
    throw BadOption("frame_rate_hz", frame_rate_hz, "must be in 0..1000");
  if (preferred_formats.empty()) throw OptionError("preferred_formats", "[]", "must not be empty");
  if (buffer_count < kMinBuffers || buffer_count > 32)
    throw BadOption("buffer_count", buffer_count, "must be in 4..32");
  CheckSection("reconnect", reconnect);
}

V4l2Camera::V4l2Camera(const V4l2Options& options, std::shared_ptr<V4l2Io> io)
    : options_(options), io_(std::move(io)), backoff_(options.reconnect) {}

V4l2Camera::~V4l2Camera() {
  Stop();
  ReleaseBuffers();
  CloseDevice();
}

std::string V4l2Camera::IoctlError(const char* name) const {
  return options_.device + ": " + name + ": " + ErrnoText(errno);
}

int V4l2Camera::Xioctl(unsigned long request, void* arg) { return io_->Ioctl(fd_, request, arg); }

std::string V4l2Camera::Open() {
  if (state_ != State::kClosed && state_ != State::kLost) {
    return options_.device + ": Open() called twice";
  }
  if (const std::string e = CheckMessage(options_); !e.empty()) return e;
  fd_ = io_->Open(options_.device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) return options_.device + ": open: " + ErrnoText(errno);
  v4l2_capability cap{};
  if (Xioctl(VIDIOC_QUERYCAP, &cap) < 0) {
    const std::string e = IoctlError("VIDIOC_QUERYCAP");
    CloseDevice();
    return e;
  }
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
    CloseDevice();
    return options_.device + ": not a streaming video capture device";
  }
  state_ = State::kOpen;
  return {};
}

std::string V4l2Camera::Configure() {
  if (state_ != State::kOpen) return options_.device + ": Configure() needs Open() first";
  std::vector<std::uint32_t> offered;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(VIDIOC_ENUM_FMT, &d) < 0) {
      if (errno == EINVAL) break;  // end of the list
      return IoctlError("VIDIOC_ENUM_FMT");
    }
    offered.push_back(d.pixelformat);
  }
  std::string tried;
  bool ok = false;
  for (PixelFormat want : options_.preferred_formats) {
    const std::uint32_t fourcc = V4l2FourCc(want);
    if (std::find(offered.begin(), offered.end(), fourcc) == offered.end()) continue;
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = static_cast<std::uint32_t>(options_.width);
    f.fmt.pix.height = static_cast<std::uint32_t>(options_.height);
    f.fmt.pix.pixelformat = fourcc;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    if (Xioctl(VIDIOC_S_FMT, &f) < 0) {
      if (errno != EINVAL) return IoctlError("VIDIOC_S_FMT");
      tried += " " + FourCcText(fourcc) + "(EINVAL)";
      continue;
    }
    PixelFormat got;
    if (f.fmt.pix.pixelformat != fourcc || !PixelFormatFromFourCc(f.fmt.pix.pixelformat, &got)) {
      tried += " " + FourCcText(fourcc) + "(became " + FourCcText(f.fmt.pix.pixelformat) + ")";
      continue;
    }
    const int w = static_cast<int>(f.fmt.pix.width), h = static_cast<int>(f.fmt.pix.height);
    if ((w != options_.width || h != options_.height) && !options_.accept_other_size) {
      std::ostringstream s;
      s << options_.device << ": asked for " << options_.width << "x" << options_.height << " "
        << FourCcText(fourcc) << ", the driver offers " << w << "x" << h
        << " (set accept_other_size to take it)";
      return s.str();
    }
    format_ = got;
    width_ = w;
    height_ = h;
    stride_ = static_cast<int>(f.fmt.pix.bytesperline);
    ok = true;
    break;
  }
  if (!ok) {
    std::string list;
    for (std::uint32_t f : offered) list += " " + FourCcText(f);
    return options_.device + ": no preferred pixel format accepted; device offers" +
           (list.empty() ? " nothing" : list) + (tried.empty() ? "" : "; tried" + tried);
  }

  if (options_.frame_rate_hz > 0) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(VIDIOC_G_PARM, &parm) == 0 &&
        (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      parm.parm.capture.timeperframe.numerator = 1000;
      parm.parm.capture.timeperframe.denominator =
          static_cast<std::uint32_t>(std::lround(options_.frame_rate_hz * 1000));
      if (Xioctl(VIDIOC_S_PARM, &parm) < 0) {
        EC_LOG(kWarning, "v4l2") << IoctlError("VIDIOC_S_PARM") << "; keeping the driver's rate";
      }
    } else {
      EC_LOG(kInfo, "v4l2") << options_.device << ": frame rate not settable; driver default";
    }
  }

  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(options_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(VIDIOC_REQBUFS, &req) < 0) return IoctlError("VIDIOC_REQBUFS");
  if (req.count < static_cast<std::uint32_t>(kMinBuffers)) {
    ReleaseBuffers();
    return options_.device + ": driver granted only " + std::to_string(req.count) +
           " mmap buffers, need at least " + std::to_string(kMinBuffers);
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (Xioctl(VIDIOC_QUERYBUF, &b) < 0) {
      const std::string e = IoctlError("VIDIOC_QUERYBUF");
      ReleaseBuffers();
      return e;
    }
    void* p = io_->Mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) {
      const std::string e =
          options_.device + ": mmap of buffer " + std::to_string(i) + ": " + ErrnoText(errno);
      ReleaseBuffers();
      return e;
    }
    buffers_.push_back({p, b.length});
  }
  state_ = State::kConfigured;
  EC_LOG(kInfo, "v4l2") << options_.device << ": " << width_ << "x" << height_ << " "
                        << ToString(format_) << ", " << buffers_.size() << " mmap buffers";
  return {};
}

std::string V4l2Camera::Start() {
  if (state_ == State::kStreaming) return {};
  if (state_ != State::kConfigured) return options_.device + ": Start() needs Configure() first";
  for (std::size_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = static_cast<std::uint32_t>(i);
    if (Xioctl(VIDIOC_QBUF, &b) < 0) return IoctlError("VIDIOC_QBUF");
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(VIDIOC_STREAMON, &type) < 0) return IoctlError("VIDIOC_STREAMON");
  have_sequence_ = false;
  state_ = State::kStreaming;
  return {};
}

void V4l2Camera::Stop() {
  if (state_ == State::kLost) {
    state_ = State::kClosed;  // stop trying to reconnect
    return;
  }
  if (state_ != State::kStreaming) return;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(VIDIOC_STREAMOFF, &type) < 0) {
    EC_LOG(kWarning, "v4l2") << IoctlError("VIDIOC_STREAMOFF");
  }
  state_ = State::kConfigured;
}

void V4l2Camera::ReleaseBuffers() {
  for (const Buffer& b : buffers_) io_->Munmap(b.start, b.length);
  const bool had = !buffers_.empty();
  buffers_.clear();
  if (fd_ >= 0 && had) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    Xioctl(VIDIOC_REQBUFS, &req);  // count 0 frees them; failure changes nothing for us
  }
}

void V4l2Camera::CloseDevice() {
  if (fd_ >= 0) io_->Close(fd_);
  fd_ = -1;
  if (state_ != State::kLost) state_ = State::kClosed;
}

void V4l2Camera::MarkLost(const std::string& why) {
  EC_LOG(kError, "v4l2") << why << "; camera lost, reconnecting with back-off";
  ++counters_.device_errors;
  ReleaseBuffers();
  state_ = State::kLost;
  CloseDevice();
  backoff_.Start(MonotonicNowNs());
}

bool V4l2Camera::TryReconnect() {
  state_ = State::kClosed;
  std::string err = Open();
  if (err.empty()) err = Configure();
  if (err.empty()) err = Start();
  if (!err.empty()) {
    ++counters_.device_errors;
    ReleaseBuffers();
    state_ = State::kLost;
    CloseDevice();
    backoff_.Failed(MonotonicNowNs());
    EC_LOG(kWarning, "v4l2") << "reconnect failed (next in "
                             << NanosToMillis(backoff_.CurrentDelay()) << " ms): " << err;
    return false;
  }
  ++counters_.reconnects;
  EC_LOG(kInfo, "v4l2") << options_.device << ": reconnected";
  return true;
}

ReadStatus V4l2Camera::Read(Frame* frame, DurationNs timeout_ns) {
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  for (;;) {
    const TimestampNs now = MonotonicNowNs();
    if (state_ == State::kLost) {
      if (!backoff_.Due(now)) {
        if (!backoff_.SleepUntilDue(now, deadline)) return ReadStatus::kTimeout;
        continue;
      }
      if (!TryReconnect()) continue;
    }
    if (state_ != State::kStreaming) {
      EC_LOG(kWarning, "v4l2") << options_.device << ": Read() while not streaming";
      return ReadStatus::kLost;
    }
    pollfd p{fd_, POLLIN, 0};
    const DurationNs left = std::max<DurationNs>(0, deadline - now);
    const int r = io_->Poll(&p, 1, static_cast<int>((left + kNanosPerMilli - 1) / kNanosPerMilli));
    if (r < 0) {
      if (errno == EINTR) continue;
      MarkLost(options_.device + ": poll: " + ErrnoText(errno));
      return ReadStatus::kLost;
    }
    if (r == 0) {
      if (MonotonicNowNs() >= deadline) return ReadStatus::kTimeout;
      continue;
    }
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
      MarkLost(options_.device + ": poll reports the device gone (revents " +
               std::to_string(p.revents) + ")");
      return ReadStatus::kLost;
    }
    const ReadStatus st = Dequeue(frame);
    if (st == ReadStatus::kTimeout) {  // EAGAIN or a skipped buffer
      if (MonotonicNowNs() >= deadline) return ReadStatus::kTimeout;
      continue;
    }
    return st;
  }
}

ReadStatus V4l2Camera::Dequeue(Frame* frame) {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(VIDIOC_DQBUF, &b) < 0) {
    if (errno == EAGAIN) return ReadStatus::kTimeout;
    MarkLost(IoctlError("VIDIOC_DQBUF"));
    return ReadStatus::kLost;
  }
  if (b.index >= buffers_.size()) {
    MarkLost(options_.device + ": VIDIOC_DQBUF returned buffer " + std::to_string(b.index) +
             " of " + std::to_string(buffers_.size()));
    return ReadStatus::kLost;
  }
  if (have_sequence_ && b.sequence > last_sequence_ + 1) {
    stats_.dropped_frames += b.sequence - last_sequence_ - 1;
  }
  have_sequence_ = true;
  last_sequence_ = b.sequence;

  bool deliver = true;
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    ++stats_.error_buffers;
    ++counters_.bad_input;
    if (stats_.error_buffers <= kMaxLoggedFrameErrors) {
      EC_LOG(kWarning, "v4l2") << options_.device << ": buffer " << b.sequence
                               << " flagged V4L2_BUF_FLAG_ERROR; skipped";
    }
    deliver = false;
  } else {
    const Buffer& buf = buffers_[b.index];
    const std::size_t used = std::min<std::size_t>(b.bytesused, buf.length);
    const std::string err = ConvertToGray(format_, static_cast<const std::uint8_t*>(buf.start),
                                          used, width_, height_, stride_, &frame->image);
    if (!err.empty()) {
      ++stats_.conversion_errors;
      ++counters_.bad_input;
      if (stats_.conversion_errors <= kMaxLoggedFrameErrors) {
        EC_LOG(kWarning, "v4l2") << options_.device << ": frame " << b.sequence << ": " << err;
      }
      deliver = false;
    }
  }
  if (deliver) {
    const TimestampNs driver_ns = static_cast<TimestampNs>(b.timestamp.tv_sec) * kNanosPerSecond +
                                  static_cast<TimestampNs>(b.timestamp.tv_usec) * kNanosPerMicro;
    const std::uint32_t clock = b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK;
    if (clock == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC && driver_ns > 0) {
      // Offset sampled now: the two clocks only drift apart by NTP slewing,
      // and a step of the wall clock should move frames with it.
      frame->time_ns = driver_ns + (RealtimeNowNs() - MonotonicNowNs());
    } else {
      frame->time_ns = RealtimeNowNs();
    }
    frame->sequence = b.sequence;
  }
  if (Xioctl(VIDIOC_QBUF, &b) < 0) {
    MarkLost(IoctlError("VIDIOC_QBUF"));
    if (!deliver) return ReadStatus::kLost;
  }
  if (!deliver) return ReadStatus::kTimeout;
  ++counters_.delivered;
  return ReadStatus::kOk;
}

}  // namespace edgecarve
