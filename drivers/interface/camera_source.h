// The camera boundary: every frame source (V4L2, GigE/Aravis, file replay)
// implements CameraSource.
//
// Lifecycle: Open -> Configure -> Start -> Read* -> Stop (-> Start again, or
// Close by destruction). Calls out of order return an error, never crash.
// Threading: one thread (the source's driver thread) owns a CameraSource and
// makes every call; Stats() may be read from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/time.h"

namespace edgecarve {

enum class ReadStatus {
  kOk,           // *frame (or *sample) was filled
  kTimeout,      // nothing arrived within the timeout; try again
  kEndOfStream,  // a finite source (replay) is exhausted
  kLost,         // the device went away; the caller reconnects with back-off
};

const char* ToString(ReadStatus status);

// Counters a source keeps; all monotonic, readable from any thread.
struct SourceCounters {
  std::atomic<std::uint64_t> delivered{0};      // frames or samples handed out
  std::atomic<std::uint64_t> bad_input{0};      // corrupt/short/unreadable items skipped
  std::atomic<std::uint64_t> device_errors{0};  // failed ioctls, lost connections
  std::atomic<std::uint64_t> reconnects{0};     // successful re-opens after a loss
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  CameraSource(const CameraSource&) = delete;
  CameraSource& operator=(const CameraSource&) = delete;

  // Device or path, for messages ("/dev/video0", "gige:127.0.0.1", "replay:/data/drive").
  virtual std::string Name() const = 0;

  // Each returns an empty string on success, else a message that names the
  // device and, for system errors, the errno text.
  virtual std::string Open() = 0;
  virtual std::string Configure() = 0;  // negotiate the configured size, format and rate
  virtual std::string Start() = 0;
  virtual void Stop() = 0;

  // Waits up to timeout_ns for the next frame, converted to 8-bit grey with
  // its timestamp on the common clock (CLOCK_REALTIME ns).
  virtual ReadStatus Read(Frame* frame, DurationNs timeout_ns) = 0;

  // Rectified pinhole intrinsics when the source knows them (replay files);
  // live cameras take theirs from configuration.
  virtual std::optional<PinholeIntrinsics> Intrinsics() const { return std::nullopt; }

  // The driver's own counters for STATUS and STATS, beyond Counters(), as
  // name and value; any thread, like Counters().
  virtual std::vector<std::pair<const char*, std::uint64_t>> DriverCounters() const { return {}; }

  const SourceCounters& Counters() const { return counters_; }

 protected:
  CameraSource() = default;
  SourceCounters counters_;
};

}  // namespace edgecarve
