// Frames from one camera thread to the core thread, through a fixed pool of
// preallocated slots: no allocation and no lock on the hot path.
//
// Slots = capacity + 2 (capacity queued, one being filled by the producer,
// one being processed by the consumer). Two SPSC rings of slot indices:
// `ready` (camera -> core) and `free` (core -> camera). Each ring has one
// producer and one consumer, so only the core ever pops `ready`.
//
// Drop policy (live and --rate realtime): the camera thread never blocks.
// The core, when it takes a frame, first discards the oldest queued frames
// until at most `max_lag` remain (counted as dropped_stale): frames are dropped
// oldest-first and the core's staleness is bounded. Only if the core stops
// taking frames altogether and `ready` fills does the camera thread discard
// the frame it just filled (dropped_full) and reuse its slot.
// Lossless policy (--rate max): nothing is dropped; the camera thread waits
// for a free slot and for room in `ready`, the core takes frames in order.
//
// Threading: Acquire/Publish/CloseProducer from the camera thread only;
// Take/Release from the core thread only; Counters()/Depth() from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/common/image.h"
#include "daemon/spsc_ring.h"
#include "daemon/wake_signal.h"

namespace edgecarve {

struct FrameQueueCounters {
  std::atomic<std::uint64_t> published{0};      // frames handed to the queue
  std::atomic<std::uint64_t> taken{0};          // frames the core processed
  std::atomic<std::uint64_t> dropped_stale{0};  // oldest frames discarded by the core
  std::atomic<std::uint64_t> dropped_full{0};   // newest frames discarded, queue full
  std::atomic<std::uint64_t> max_depth{0};      // highest queue depth seen
};

class FrameQueue {
 public:
  FrameQueue(int capacity, int max_lag, bool lossless);
  FrameQueue(const FrameQueue&) = delete;
  FrameQueue& operator=(const FrameQueue&) = delete;

  // Producer: the slot to read the next frame into. In drop mode always
  // succeeds; in lossless mode may wait up to timeout_ns and return nullptr.
  Frame* Acquire(DurationNs timeout_ns);
  // Producer: hands the acquired slot to the core. Drop mode: true, or false
  // when the frame was dropped (queue full; the slot stays acquired for the
  // next frame). Lossless mode: waits up to timeout_ns for room, false on
  // timeout (the slot stays acquired; call Publish again).
  bool Publish(DurationNs timeout_ns);
  // Producer: no more frames will come (end of a replay).
  void CloseProducer();

  // Consumer: the next frame, waiting up to timeout_ns; nullptr on timeout
  // or when closed and drained. The frame stays valid until Release().
  const Frame* Take(DurationNs timeout_ns);
  void Release();
  // Consumer: producer closed and every frame taken.
  bool Drained() const;

  std::size_t Depth() const { return ready_.SizeApprox(); }
  const FrameQueueCounters& Counters() const { return counters_; }
  bool Lossless() const { return lossless_; }

 private:
  std::vector<Frame> slots_;
  SpscRing<int> ready_;
  SpscRing<int> free_;
  const std::size_t max_lag_;
  const bool lossless_;
  int writing_ = -1;  // producer's slot
  int reading_ = -1;  // consumer's slot
  std::atomic<bool> closed_{false};
  WakeSignal ready_signal_;  // a frame was published or the producer closed
  WakeSignal free_signal_;   // a slot or ready room was returned
  FrameQueueCounters counters_;
};

}  // namespace edgecarve
