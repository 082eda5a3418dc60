#include "drivers/aravis/aravis_camera.h"

#include <arpa/inet.h>
#include <arv.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {
namespace {

constexpr std::uint16_t kGvcpPort = 3956;
constexpr std::uint64_t kMaxLoggedFrameErrors = 20;

struct FormatEntry {
  PixelFormat format;
  ArvPixelFormat arv;
};
constexpr FormatEntry kFormats[] = {
    {PixelFormat::kGrey8, ARV_PIXEL_FORMAT_MONO_8},
    {PixelFormat::kBayerRggb8, ARV_PIXEL_FORMAT_BAYER_RG_8},
    {PixelFormat::kBayerBggr8, ARV_PIXEL_FORMAT_BAYER_BG_8},
    {PixelFormat::kBayerGrbg8, ARV_PIXEL_FORMAT_BAYER_GR_8},
    {PixelFormat::kBayerGbrg8, ARV_PIXEL_FORMAT_BAYER_GB_8},
    {PixelFormat::kYuyv, ARV_PIXEL_FORMAT_YUV_422_YUYV_PACKED},
};

bool FromArv(ArvPixelFormat arv, PixelFormat* out) {
  for (const auto& e : kFormats) {
    if (e.arv == arv) {
      *out = e.format;
      return true;
    }
  }
  return false;
}

// Splits "name@address" / "address".
void SplitCamera(const std::string& camera, std::string* name, std::string* address) {
  const std::size_t at = camera.rfind('@');
  if (at == std::string::npos) {
    name->clear();
    *address = camera;
  } else {
    *name = camera.substr(0, at);
    *address = camera.substr(at + 1);
  }
}

// The local address the kernel would use to reach the camera; connect() on
// a UDP socket only selects a route, it sends nothing.
std::string LocalAddressFor(const std::string& address, std::string* error) {
  const int s = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s < 0) {
    *error = "socket: " + ErrnoText(errno);
    return {};
  }
  sockaddr_in dst{};
  dst.sin_family = AF_INET;
  dst.sin_port = htons(kGvcpPort);
  inet_pton(AF_INET, address.c_str(), &dst.sin_addr);
  sockaddr_in local{};
  socklen_t len = sizeof local;
  if (connect(s, reinterpret_cast<sockaddr*>(&dst), sizeof dst) != 0 ||
      getsockname(s, reinterpret_cast<sockaddr*>(&local), &len) != 0) {
    *error = "no route to " + address + ": " + ErrnoText(errno);
    close(s);
    return {};
  }
  close(s);
  char buf[INET_ADDRSTRLEN];
  inet_ntop(AF_INET, &local.sin_addr, buf, sizeof buf);
  return buf;
}

std::string TakeError(GError* err) {
  std::string m = err != nullptr && err->message != nullptr ? err->message : "unknown error";
  if (err != nullptr) g_error_free(err);
  return m;
}

}  // namespace

struct AravisCamera::Impl {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  gulong lost_handler = 0;
  std::atomic<bool> control_lost{false};
  PixelFormat format = PixelFormat::kGrey8;
  int width = 0, height = 0;
  bool streaming = false, configured = false, lost = false;
  bool have_frame_id = false;
  guint64 last_frame_id = 0;
  guint64 reported_missing = 0;

  static void OnControlLost(ArvDevice*, gpointer self) {
    // Emitted from Aravis' heartbeat thread: only set the flag.
    static_cast<Impl*>(self)->control_lost = true;
  }
  void Release() {
    if (stream != nullptr) {
      g_object_unref(stream);
      stream = nullptr;
    }
    if (camera != nullptr) {
      ArvDevice* dev = arv_camera_get_device(camera);
      if (lost_handler != 0 && dev != nullptr) g_signal_handler_disconnect(dev, lost_handler);
      lost_handler = 0;
      g_object_unref(camera);
      camera = nullptr;
    }
    streaming = configured = false;
  }
};

void VisitOptions(OptionVisitor& v, AravisOptions& o) {
  v.Field("camera", o.camera);
  v.Field("width", o.width);
  v.Field("height", o.height);
  v.Field("offset_x", o.offset_x);
  v.Field("offset_y", o.offset_y);
  v.Field("frame_rate_hz", o.frame_rate_hz);
  v.Field("exposure_us", o.exposure_us);
  v.Field("gain_db", o.gain_db);
  v.Field("buffer_count", o.buffer_count);
  v.Field("packet_socket", o.packet_socket);
  v.Field("socket_buffer_bytes", o.socket_buffer_bytes);
}

std::vector<std::pair<const char*, std::uint64_t>> AravisCamera::DriverCounters() const {
  return {{"incomplete_frames", stats_.incomplete_frames.load()},
          {"missing_packets", stats_.missing_packets.load()},
          {"dropped_frames", stats_.dropped_frames.load()},
          {"conversion_errors", stats_.conversion_errors.load()}};
}

void AravisOptions::Check() const {
  std::string name, address;
  SplitCamera(camera, &name, &address);
  in_addr a{};
  if (camera.empty() || inet_pton(AF_INET, address.c_str(), &a) != 1) {
    throw BadOption("camera", camera,
                    "must be an IPv4 address or name@address (a bare name would need broadcast "
                    "discovery)");
  }
  const std::pair<const char*, int> region[] = {
      {"width", width}, {"height", height}, {"offset_x", offset_x}, {"offset_y", offset_y}};
  for (const auto& [field, v] : region) {
    if (v < 0) throw BadOption(field, v, "must be >= 0");
  }
  if (preferred_formats.empty()) throw OptionError("preferred_formats", "[]", "must not be empty");
  for (PixelFormat f : preferred_formats) {
    if (f == PixelFormat::kMjpeg) {
      throw OptionError("preferred_formats", "mjpeg", "must be GigE Vision pixel formats");
    }
  }
  if (!(frame_rate_hz >= 0)) throw BadOption("frame_rate_hz", frame_rate_hz, "must be >= 0");
  if (!(exposure_us >= 0)) throw BadOption("exposure_us", exposure_us, "must be >= 0");
  if (buffer_count < 2 || buffer_count > 256)
    throw BadOption("buffer_count", buffer_count, "must be in 2..256");
  if (socket_buffer_bytes < 0)
    throw BadOption("socket_buffer_bytes", socket_buffer_bytes, "must be >= 0");
  CheckSection("reconnect", reconnect);
}

AravisCamera::AravisCamera(const AravisOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()), backoff_(options.reconnect) {}

AravisCamera::~AravisCamera() {
  Stop();
  impl_->Release();
}

PixelFormat AravisCamera::Format() const { return impl_->format; }
int AravisCamera::Width() const { return impl_->width; }
int AravisCamera::Height() const { return impl_->height; }

std::string AravisCamera::Open() {
  if (impl_->camera != nullptr) return Name() + ": Open() called twice";
  if (const std::string e = CheckMessage(options_); !e.empty()) return e;
  std::string name, address, err;
  SplitCamera(options_.camera, &name, &address);
  const std::string local = LocalAddressFor(address, &err);
  if (local.empty()) return Name() + ": " + err;
  GInetAddress* iface = g_inet_address_new_from_string(local.c_str());
  GInetAddress* dev_addr = g_inet_address_new_from_string(address.c_str());
  GError* gerr = nullptr;
  // Opened by address: no GVCP discovery, hence no broadcast.
  ArvDevice* device = arv_gv_device_new(iface, dev_addr, &gerr);
  g_object_unref(iface);
  g_object_unref(dev_addr);
  if (device == nullptr) return Name() + ": cannot connect: " + TakeError(gerr);
  impl_->camera = arv_camera_new_with_device(device, &gerr);
  if (impl_->camera == nullptr) {
    g_object_unref(device);
    return Name() + ": not a usable camera: " + TakeError(gerr);
  }
  impl_->lost_handler =
      g_signal_connect(device, "control-lost", G_CALLBACK(&Impl::OnControlLost), impl_.get());
  g_object_unref(device);  // the camera holds its own reference
  impl_->control_lost = false;

  if (!name.empty()) {
    const char* vendor = arv_camera_get_vendor_name(impl_->camera, nullptr);
    const char* model = arv_camera_get_model_name(impl_->camera, nullptr);
    const char* serial = arv_camera_get_device_serial_number(impl_->camera, nullptr);
    const std::string full = std::string(vendor ? vendor : "") + "-" + (model ? model : "") + "-" +
                             (serial ? serial : "");
    if (name != full && name != (serial ? serial : "")) {
      impl_->Release();
      return Name() + ": the camera at " + address + " is " + full + ", not " + name;
    }
  }
  return {};
}

std::string AravisCamera::Configure() {
  ArvCamera* cam = impl_->camera;
  if (cam == nullptr) return Name() + ": Configure() needs Open() first";
  if (impl_->configured) return {};
  GError* gerr = nullptr;
  auto failed = [&](const char* what) {
    return gerr != nullptr ? Name() + ": " + what + ": " + TakeError(gerr) : std::string();
  };
  if (options_.width > 0 && options_.height > 0) {
    arv_camera_set_region(cam, options_.offset_x, options_.offset_y, options_.width,
                          options_.height, &gerr);
    if (std::string e = failed("setting the region"); !e.empty()) return e;
  }
  guint n = 0;
  gint64* available = arv_camera_dup_available_pixel_formats(cam, &n, &gerr);
  if (std::string e = failed("reading PixelFormat"); !e.empty()) return e;
  bool chosen = false;
  for (PixelFormat want : options_.preferred_formats) {
    for (const auto& entry : kFormats) {
      if (entry.format != want) continue;
      for (guint i = 0; i < n && !chosen; ++i) {
        if (static_cast<ArvPixelFormat>(available[i]) != entry.arv) continue;
        arv_camera_set_pixel_format(cam, entry.arv, &gerr);
        if (gerr != nullptr) {
          EC_LOG(kWarning, "aravis")
              << Name() << ": PixelFormat " << ToString(want) << ": " << TakeError(gerr);
          gerr = nullptr;
          continue;
        }
        chosen = true;
      }
    }
    if (chosen) break;
  }
  g_free(available);
  if (!chosen) return Name() + ": the camera offers none of the preferred pixel formats";
  const ArvPixelFormat actual = arv_camera_get_pixel_format(cam, &gerr);
  if (std::string e = failed("reading PixelFormat"); !e.empty()) return e;
  if (!FromArv(actual, &impl_->format)) return Name() + ": camera kept an unsupported pixel format";
  gint x, y;
  arv_camera_get_region(cam, &x, &y, &impl_->width, &impl_->height, &gerr);
  if (std::string e = failed("reading the region"); !e.empty()) return e;
  if (options_.frame_rate_hz > 0) {
    arv_camera_set_frame_rate(cam, options_.frame_rate_hz, &gerr);
    if (std::string e = failed("setting AcquisitionFrameRate"); !e.empty()) return e;
  }
  if (options_.exposure_us > 0) {
    arv_camera_set_exposure_time(cam, options_.exposure_us, &gerr);
    if (std::string e = failed("setting ExposureTime"); !e.empty()) return e;
  }
  if (options_.gain_db >= 0) {
    arv_camera_set_gain(cam, options_.gain_db, &gerr);
    if (std::string e = failed("setting Gain"); !e.empty()) return e;
  }

  arv_camera_gv_set_stream_options(cam, options_.packet_socket
                                            ? ARV_GV_STREAM_OPTION_NONE
                                            : ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  impl_->stream = arv_camera_create_stream(cam, nullptr, nullptr, &gerr);
  if (impl_->stream == nullptr) return Name() + ": creating the stream: " + TakeError(gerr);
  // Used by the UDP path (no CAP_NET_RAW): the default buffer loses most
  // packets of a large frame, so ask for a whole frame's worth.
  if (options_.socket_buffer_bytes > 0) {
    g_object_set(impl_->stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED,
                 "socket-buffer-size", options_.socket_buffer_bytes, nullptr);
  } else {
    g_object_set(impl_->stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO,
                 "socket-buffer-size", 0, nullptr);
  }
  const guint payload = arv_camera_get_payload(cam, &gerr);
  if (std::string e = failed("reading PayloadSize"); !e.empty()) return e;
  for (int i = 0; i < options_.buffer_count; ++i) {
    arv_stream_push_buffer(impl_->stream, arv_buffer_new(payload, nullptr));
  }
  impl_->configured = true;
  EC_LOG(kInfo, "aravis") << Name() << ": " << impl_->width << "x" << impl_->height << " "
                          << ToString(impl_->format) << ", " << options_.buffer_count
                          << " buffers of " << payload << " bytes, "
                          << (options_.packet_socket ? "packet socket if permitted" : "UDP socket");
  return {};
}

std::string AravisCamera::Start() {
  if (impl_->streaming) return {};
  if (!impl_->configured) return Name() + ": Start() needs Configure() first";
  GError* gerr = nullptr;
  arv_camera_start_acquisition(impl_->camera, &gerr);
  if (gerr != nullptr) return Name() + ": AcquisitionStart: " + TakeError(gerr);
  impl_->streaming = true;
  impl_->have_frame_id = false;
  return {};
}

void AravisCamera::Stop() {
  if (impl_->lost) {
    impl_->lost = false;  // stop reconnecting
    return;
  }
  if (!impl_->streaming) return;
  GError* gerr = nullptr;
  arv_camera_stop_acquisition(impl_->camera, &gerr);
  if (gerr != nullptr) {
    EC_LOG(kWarning, "aravis") << Name() << ": AcquisitionStop: " << TakeError(gerr);
  }
  impl_->streaming = false;
}

void AravisCamera::MarkLost(const std::string& why) {
  EC_LOG(kError, "aravis") << Name() << ": " << why << "; reconnecting with back-off";
  ++counters_.device_errors;
  impl_->Release();
  impl_->lost = true;
  backoff_.Start(MonotonicNowNs());
}

bool AravisCamera::TryReconnect() {
  std::string err = Open();
  if (err.empty()) err = Configure();
  if (err.empty()) err = Start();
  if (!err.empty()) {
    ++counters_.device_errors;
    impl_->Release();
    backoff_.Failed(MonotonicNowNs());
    EC_LOG(kWarning, "aravis") << "reconnect failed (next in "
                               << NanosToMillis(backoff_.CurrentDelay()) << " ms): " << err;
    return false;
  }
  impl_->lost = false;
  ++counters_.reconnects;
  EC_LOG(kInfo, "aravis") << Name() << ": reconnected";
  return true;
}

ReadStatus AravisCamera::Read(Frame* frame, DurationNs timeout_ns) {
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  for (;;) {
    const TimestampNs now = MonotonicNowNs();
    if (impl_->lost) {
      if (!backoff_.Due(now)) {
        if (!backoff_.SleepUntilDue(now, deadline)) return ReadStatus::kTimeout;
        continue;
      }
      if (!TryReconnect()) continue;
    }
    if (!impl_->streaming) {
      EC_LOG(kWarning, "aravis") << Name() << ": Read() while not streaming";
      return ReadStatus::kLost;
    }
    if (impl_->control_lost) {
      MarkLost("control lost (no GVCP heartbeat answer)");
      return ReadStatus::kLost;
    }
    // Short pops so a lost control connection is noticed within ~100 ms.
    const DurationNs slice =
        std::min<DurationNs>(std::max<DurationNs>(0, deadline - now), 100 * kNanosPerMilli);
    const ReadStatus st = Pop(frame, slice);
    if (st == ReadStatus::kTimeout && MonotonicNowNs() < deadline) continue;
    return st;
  }
}

ReadStatus AravisCamera::Pop(Frame* frame, DurationNs timeout_ns) {
  ArvBuffer* buf =
      arv_stream_timeout_pop_buffer(impl_->stream, static_cast<guint64>(timeout_ns / 1000));
  if (ARV_IS_GV_STREAM(impl_->stream)) {
    guint64 resent = 0, missing = 0;
    arv_gv_stream_get_statistics(ARV_GV_STREAM(impl_->stream), &resent, &missing);
    if (missing > impl_->reported_missing)
      stats_.missing_packets += missing - impl_->reported_missing;
    impl_->reported_missing = missing;
  }
  if (buf == nullptr) return ReadStatus::kTimeout;
  ReadStatus result = ReadStatus::kTimeout;  // "nothing delivered, keep going"
  const ArvBufferStatus status = arv_buffer_get_status(buf);
  if (status != ARV_BUFFER_STATUS_SUCCESS) {
    ++stats_.incomplete_frames;
    ++counters_.bad_input;
    if (stats_.incomplete_frames <= kMaxLoggedFrameErrors) {
      EC_LOG(kWarning, "aravis") << Name() << ": frame " << arv_buffer_get_frame_id(buf)
                                 << " incomplete (status " << static_cast<int>(status)
                                 << "); skipped";
    }
  } else {
    const guint64 id = arv_buffer_get_frame_id(buf);
    if (impl_->have_frame_id) {
      // GVSP v1 ids are 16-bit and skip 0 when they wrap.
      guint64 expected = impl_->last_frame_id + 1;
      if (expected > 0xFFFF && id <= 0xFFFF) expected = 1;
      if (id > expected) stats_.dropped_frames += id - expected;
    }
    impl_->have_frame_id = true;
    impl_->last_frame_id = id;
    PixelFormat fmt;
    std::size_t size = 0;
    const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_data(buf, &size));
    const int w = arv_buffer_get_image_width(buf), h = arv_buffer_get_image_height(buf);
    std::string err;
    if (!FromArv(arv_buffer_get_image_pixel_format(buf), &fmt)) {
      err = "unsupported pixel format in the stream";
    } else {
      err = ConvertToGray(fmt, data, size, w, h, 0, &frame->image);
    }
    if (!err.empty()) {
      ++stats_.conversion_errors;
      ++counters_.bad_input;
      if (stats_.conversion_errors <= kMaxLoggedFrameErrors) {
        EC_LOG(kWarning, "aravis") << Name() << ": frame " << id << ": " << err;
      }
    } else {
      // Host reception time of the frame's first packet (CLOCK_REALTIME):
      // the camera's own timestamp runs on an unsynchronised clock.
      const guint64 sys = arv_buffer_get_system_timestamp(buf);
      frame->time_ns = sys > 0 ? static_cast<TimestampNs>(sys) : RealtimeNowNs();
      frame->sequence = id;
      ++counters_.delivered;
      result = ReadStatus::kOk;
    }
  }
  arv_stream_push_buffer(impl_->stream, buf);
  return result;
}

}  // namespace edgecarve
