// Pose samples from one pose-source thread to the core thread.
//
// Samples are small and needed for interpolation, so they are never dropped
// by policy: the ring is sized for seconds of samples, and an overflow (the
// core stalled for that long) is counted as an error. In lossless replay the
// pose thread waits for room instead, which also keeps a fast replayed pose
// stream from running arbitrarily far ahead of the frames.
// Threading: Push/CloseProducer from the pose thread; Pop/Peek from the core.
#pragma once

#include <atomic>
#include <cstdint>

#include "daemon/spsc_ring.h"
#include "daemon/wake_signal.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

class PoseQueue {
 public:
  PoseQueue(int capacity, bool lossless)
      : ring_(static_cast<std::size_t>(capacity)), lossless_(lossless) {}

  // Producer. Drop mode: false (and overflow counted) when full. Lossless:
  // waits up to timeout_ns for room, false on timeout (retry).
  bool Push(const PoseSample& sample, DurationNs timeout_ns) {
    const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
    while (true) {
      const std::uint32_t seen = space_signal_.Sequence();
      if (ring_.TryPush(sample)) {
        pushed_.fetch_add(1, std::memory_order_relaxed);
        data_signal_.Notify();
        return true;
      }
      if (!lossless_) {
        overflow_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
      const DurationNs left = deadline - MonotonicNowNs();
      if (left <= 0) return false;
      space_signal_.WaitFor(seen, left);
    }
  }
  void CloseProducer() {
    closed_.store(true, std::memory_order_release);
    data_signal_.Notify();
  }

  // Consumer.
  const PoseSample* Peek() { return ring_.Front(); }
  std::optional<PoseSample> Pop() {
    auto sample = ring_.TryPop();
    if (sample) space_signal_.Notify();
    return sample;
  }
  bool Lossless() const { return lossless_; }
  bool Closed() const { return closed_.load(std::memory_order_acquire); }
  WakeSignal& DataSignal() { return data_signal_; }

  std::size_t Depth() const { return ring_.SizeApprox(); }
  std::uint64_t Pushed() const { return pushed_.load(std::memory_order_relaxed); }
  std::uint64_t Overflows() const { return overflow_.load(std::memory_order_relaxed); }

 private:
  SpscRing<PoseSample> ring_;
  const bool lossless_;
  std::atomic<bool> closed_{false};
  std::atomic<std::uint64_t> pushed_{0};
  std::atomic<std::uint64_t> overflow_{0};
  WakeSignal data_signal_;
  WakeSignal space_signal_;
};

}  // namespace edgecarve
