// One thread per source: it owns the driver object and feeds its queue.
//
// A lost device is re-opened with exponential back-off (0.1 s doubling to
// 5 s); the driver counts the reconnects. End of stream (replay) closes the
// queue. Stop requests are seen within the read timeout.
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

class CameraThread {
 public:
  // The source must already be opened, configured and started.
  CameraThread(CameraSource* source, FrameQueue* queue, DurationNs read_timeout_ns);
  ~CameraThread();
  void Start();
  void RequestStop() { stop_.store(true); }
  void Join();
  SourceState State() const { return state_.load(); }
  const std::string& Name() const { return name_; }

 private:
  void Run();
  bool Reconnect();

  CameraSource* source_;
  FrameQueue* queue_;
  DurationNs timeout_ns_;
  std::string name_;
  std::atomic<bool> stop_{false};
  std::atomic<SourceState> state_{SourceState::kStarting};
  std::thread thread_;
};

class PoseThread {
 public:
  // The source must already be started.
  PoseThread(PoseSource* source, PoseQueue* queue, DurationNs read_timeout_ns);
  ~PoseThread();
  void Start();
  void RequestStop() { stop_.store(true); }
  void Join();
  SourceState State() const { return state_.load(); }
  const std::string& Name() const { return name_; }

 private:
  void Run();

  PoseSource* source_;
  PoseQueue* queue_;
  DurationNs timeout_ns_;
  std::string name_;
  std::atomic<bool> stop_{false};
  std::atomic<SourceState> state_{SourceState::kStarting};
  std::thread thread_;
};

}  // namespace edgecarve
