// GigE Vision camera through Aravis 0.8: stream with a pool of buffers,
// packet-socket receive when the process may open one (CAP_NET_RAW) and
// otherwise UDP with an enlarged socket buffer, frame timestamps on the
// common clock, incomplete frames (missing packets) counted and skipped,
// and reconnection with back-off after Aravis reports the control
// connection lost.
//
// The camera is addressed by IPv4 address, optionally with the name it must
// report ("Vendor-Model-Serial@192.168.1.20", or "SERIAL@address"). Nothing
// here ever broadcasts GVCP discovery: the device is opened directly by
// address (arv_gv_device_new), so a bare name is refused by Check().
//
// Lifecycle as CameraSource: Open (connect, identity check) -> Configure
// (region, pixel format, rate, exposure, gain, stream + buffer pool) ->
// Start (acquisition) -> Read* -> Stop. Aravis runs its own stream and
// heartbeat threads; everything else happens on the owning thread, and
// Counters()/Stats() may be read from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "core/common/options.h"
#include "drivers/interface/backoff.h"
#include "drivers/interface/camera_source.h"
#include "drivers/pixel/pixel_format.h"

namespace edgecarve {

struct AravisOptions {
  std::string camera;              // "address" or "name@address", IPv4
  int width = 0, height = 0;       // region size, pixels; 0 = keep the camera's
  int offset_x = 0, offset_y = 0;  // region origin, pixels
  // Negotiation order (GenICam Mono8, BayerRG8/BG8/GR8/GB8, YUV422 YUYV).
  std::vector<PixelFormat> preferred_formats = {PixelFormat::kGrey8,      PixelFormat::kBayerRggb8,
                                                PixelFormat::kBayerBggr8, PixelFormat::kBayerGrbg8,
                                                PixelFormat::kBayerGbrg8, PixelFormat::kYuyv};
  double frame_rate_hz = 0;   // AcquisitionFrameRate; 0 = keep
  double exposure_us = 0;     // ExposureTime; 0 = keep
  double gain_db = -1;        // Gain; < 0 = keep
  int buffer_count = 8;       // stream buffer pool, >= 2
  bool packet_socket = true;  // try the PF_PACKET ring (falls back to UDP without CAP_NET_RAW)
  // UDP receive buffer, bytes: 0 = one frame's payload (Aravis' AUTO mode).
  // The kernel caps it at net.core.rmem_max.
  int socket_buffer_bytes = 0;
  BackoffOptions reconnect;

  void Check() const;  // throws OptionError
};

// The configurable fields (preferred_formats and reconnect keep their defaults).
void VisitOptions(OptionVisitor& v, AravisOptions& o);

struct AravisStats {
  std::atomic<std::uint64_t> incomplete_frames{
      0};                                         // buffers not SUCCESS (missing packets, timeouts)
  std::atomic<std::uint64_t> missing_packets{0};  // Aravis' GVSP counter, cumulative per stream
  std::atomic<std::uint64_t> dropped_frames{0};   // gaps in the GVSP frame ids
  std::atomic<std::uint64_t> conversion_errors{0};
};

class AravisCamera final : public CameraSource {
 public:
  explicit AravisCamera(const AravisOptions& options);
  ~AravisCamera() override;

  std::string Name() const override { return "gige:" + options_.camera; }
  std::string Open() override;
  std::string Configure() override;
  std::string Start() override;
  void Stop() override;
  ReadStatus Read(Frame* frame, DurationNs timeout_ns) override;

  const AravisStats& Stats() const { return stats_; }
  std::vector<std::pair<const char*, std::uint64_t>> DriverCounters() const override;
  PixelFormat Format() const;
  int Width() const;
  int Height() const;

 private:
  struct Impl;
  ReadStatus Pop(Frame* frame, DurationNs timeout_ns);
  void MarkLost(const std::string& why);
  bool TryReconnect();

  AravisOptions options_;
  std::unique_ptr<Impl> impl_;
  Backoff backoff_;
  AravisStats stats_;
};

}  // namespace edgecarve
