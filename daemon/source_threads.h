// One thread per source: it owns the driver object and feeds its queue.
//
// SourceThread holds what every source thread shares (the thread, stop
// flag, state and the handling of end of stream and loss); CameraThread and
// PoseThread only say how one item is read and handed to their queue.
// A lost device is not re-opened here: the drivers do it themselves inside
// later Read() calls, with their own back-off, and count each recovery in
// Counters().reconnects (drivers/interface/camera_source.h), so the
// reconnects reported in STATS are the drivers' own. End of stream (replay,
// finished logs) closes the queue. Stop requests are seen within the read
// timeout.
// Threading: Start/RequestStop/Join from the owner; State() from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "daemon/frame_queue.h"
#include "daemon/pose_queue.h"
#include "drivers/interface/camera_source.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

enum class SourceState { kStarting, kRunning, kReconnecting, kEnded, kStopped };
const char* ToString(SourceState state);

class SourceThread {
 public:
  virtual ~SourceThread();
  SourceThread(const SourceThread&) = delete;
  SourceThread& operator=(const SourceThread&) = delete;

  void Start();
  void RequestStop() { stop_.store(true); }
  void Join();
  SourceState State() const { return state_.load(); }
  const std::string& Name() const { return name_; }

 protected:
  SourceThread(std::string name, const char* log_tag, DurationNs read_timeout_ns);
  // Reads one item and hands it to the queue; the status of the read.
  virtual ReadStatus Step() = 0;
  // After the loop: close the queue and stop the source.
  virtual void Finish() = 0;
  // Must be called by the derived destructor (the thread calls Step()).
  void StopAndJoin();

  bool Stopping() const { return stop_.load(); }
  const DurationNs timeout_ns_;

 private:
  void Run();

  const std::string name_;
  const char* log_tag_;
  std::atomic<bool> stop_{false};
  std::atomic<SourceState> state_{SourceState::kStarting};
  std::thread thread_;
};

class CameraThread final : public SourceThread {
 public:
  // The source must already be opened, configured and started.
  CameraThread(CameraSource* source, FrameQueue* queue, DurationNs read_timeout_ns);
  ~CameraThread() override { StopAndJoin(); }

 private:
  ReadStatus Step() override;
  void Finish() override;

  CameraSource* source_;
  FrameQueue* queue_;
  // Frame sequence numbers restart when a camera is re-opened (V4L2) and
  // wrap at 16 bits (GigE Vision); the core needs them increasing, so a
  // number that does not increase is rebased to continue after the last.
  std::uint64_t sequence_offset_ = 0;
  std::uint64_t last_sequence_ = 0;
  bool have_sequence_ = false;
};

class PoseThread final : public SourceThread {
 public:
  // The source must already be started.
  PoseThread(PoseSource* source, PoseQueue* queue, DurationNs read_timeout_ns);
  ~PoseThread() override { StopAndJoin(); }

 private:
  ReadStatus Step() override;
  void Finish() override;

  PoseSource* source_;
  PoseQueue* queue_;
};

}  // namespace edgecarve
