// The recorder: every frame the core processed, with the vehicle pose the
// core used for it, written to a recording (drivers/replay/recording.h) on
// the recorder's own thread, so that the drive can be replayed bit for bit;
// and the raw CAN frames and GNSS lines the pose source read (OfferLine,
// from the pose thread), which the log replay backends can read again.
//
// Full policy: the core hands a frame over with Offer(), which copies it
// into a free slot of a bounded queue (RecordOptions::queue_frames) and
// returns; when the queue is full (the disk cannot keep up) the frame is
// dropped and counted, never waited for. A frame whose write fails (disk
// full, I/O error) is dropped and counted too; later frames are tried again.
// When the recording has reached max_bytes, recording stops for good
// (logged, STATUS record.state "limit_reached"); mapping goes on. While the
// disk has less than min_free_mb free, frames and lines are dropped
// (counted) and recording resumes when space comes back.
// Threading: Offer() from the core thread; the recorder thread (nice 10) owns the
// sink; Stats()/Json() from any thread (atomics); Start/Finish from the
// daemon's main thread. Queue and slots are under mutex_, held only to
// move a slot, never while copying pixels or writing.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/common/stats_fields.h"
#include "daemon/options.h"
#include "drivers/replay/recording.h"

namespace edgecarve {

#define EDGECARVE_RECORD_FIELDS(X)                                                               \
  X(std::uint64_t, offered, kSum, "frames the core processed and handed to the recorder")        \
  X(std::uint64_t, recorded, kSum, "frames written to the recording")                            \
  X(std::uint64_t, dropped_queue_full, kSum,                                                     \
    "frames dropped because the recorder's queue was full (the disk did not keep up)")           \
  X(std::uint64_t, dropped_write_failed, kSum,                                                   \
    "frames dropped because writing them failed (disk full, I/O error)")                         \
  X(std::uint64_t, dropped_after_limit, kSum, "frames not recorded after max_bytes was reached") \
  X(std::uint64_t, dropped_low_space, kSum,                                                      \
    "frames not recorded while the disk had less than min_free_mb free")                         \
  X(std::uint64_t, bytes, kSum, "bytes in the recording (images, index, header, configuration)") \
  X(std::uint64_t, queue_depth, kState, "frames waiting for the recorder thread")                \
  X(std::uint64_t, lines_recorded, kSum, "raw CAN and GNSS lines written (can.log, gnss.log)")   \
  X(std::uint64_t, lines_dropped, kSum,                                                          \
    "raw lines dropped: their queue was full, their write failed, or after max_bytes")

struct RecordCounters {
  EDGECARVE_RECORD_FIELDS(EDGECARVE_STATS_ATOMIC)
};

class Recorder {
 public:
  // `sink` receives the frames; `bytes_at_start` are what it wrote already
  // (header, configuration); `dir` names the recording in the status.
  Recorder(const RecordOptions& options, std::unique_ptr<FrameRecordSink> sink,
           std::uint64_t bytes_at_start, std::string dir);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void Start();
  // Core thread: queue a copy of the frame, or drop it (counted).
  void Offer(const Frame& frame, const Rigid3d& world_from_vehicle);
  // Pose thread: queue one raw input line (with its newline), or drop it
  // (counted) when RecordOptions::queue_lines wait.
  void OfferLine(RawLog log, std::string line);
  // Core thread: the world anchor learnt at the first fix, written into the
  // recording's header before any later frame (live sources without a
  // configured origin).
  void SetOrigin(const GeoOrigin& origin);
  // Writes what is queued, then ends the thread (the core has stopped).
  void Finish();

  const RecordCounters& Counters() const { return counters_; }
  // "recording", "limit_reached" or "stopped".
  const char* State() const;
  nlohmann::json Json() const;  // the "record" object of STATUS and STATS

 private:
  struct Slot {
    Frame frame;
    Rigid3d world_from_vehicle = Rigid3d::Identity();
  };
  void Run();
  void Write(Slot& slot);
  // Writes the queued lines, one batch per log; recorder thread, mutex_ held
  // on entry and exit (released while writing).
  void WriteLines(std::unique_lock<std::mutex>& lock);

  const RecordOptions options_;
  const std::string dir_;
  std::unique_ptr<FrameRecordSink> sink_;  // recorder thread only
  RecordCounters counters_;
  std::atomic<bool> limit_reached_{false};
  std::atomic<bool> stopped_{false};
  std::uint64_t last_frame_bytes_ = 0;  // recorder thread only
  // True when the disk has at least min_free_mb free (recorder thread).
  bool RoomOnDisk();

  std::mutex mutex_;
  std::condition_variable ready_;
  std::optional<GeoOrigin> pending_origin_;  // under mutex_
  std::deque<std::unique_ptr<Slot>> queue_;
  // Slots to reuse with their pixel buffers; at most queue_frames + 1 exist
  // (the queue and the one being written).
  std::vector<std::unique_ptr<Slot>> free_;
  std::deque<std::pair<RawLog, std::string>> lines_;
  bool finish_ = false;
  std::thread thread_;
};

}  // namespace edgecarve
