#include "daemon/frame_queue.h"

#include <cassert>

namespace edgecarve {
namespace {

void RaiseMax(std::atomic<std::uint64_t>& max, std::uint64_t value) {
  std::uint64_t seen = max.load(std::memory_order_relaxed);
  while (value > seen && !max.compare_exchange_weak(seen, value, std::memory_order_relaxed)) {
  }
}

}  // namespace

FrameQueue::FrameQueue(int capacity, int max_lag, bool lossless)
    : slots_(static_cast<std::size_t>(capacity) + 2),
      ready_(static_cast<std::size_t>(capacity)),
      free_(static_cast<std::size_t>(capacity) + 2),
      max_lag_(static_cast<std::size_t>(max_lag)),
      lossless_(lossless) {
  assert(capacity >= 1 && max_lag >= 1);
  for (int i = 0; i < static_cast<int>(slots_.size()); ++i) free_.TryPush(i);
}

Frame* FrameQueue::Acquire(DurationNs timeout_ns) {
  if (writing_ >= 0) return &slots_[writing_];
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  while (true) {
    const std::uint32_t seen = free_signal_.Sequence();
    if (auto index = free_.TryPop()) {
      writing_ = *index;
      return &slots_[writing_];
    }
    // Drop mode never gets here: with capacity + 2 slots a free one exists
    // whenever the producer holds none (see the class comment).
    const DurationNs left = deadline - MonotonicNowNs();
    if (left <= 0) return nullptr;
    free_signal_.WaitFor(seen, left);
  }
}

bool FrameQueue::Publish(DurationNs timeout_ns) {
  assert(writing_ >= 0);
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  while (true) {
    const std::uint32_t seen = free_signal_.Sequence();
    if (ready_.TryPush(writing_)) {
      writing_ = -1;
      counters_.published.fetch_add(1, std::memory_order_relaxed);
      RaiseMax(counters_.max_depth, ready_.SizeApprox());
      ready_signal_.Notify();
      return true;
    }
    if (!lossless_) {
      counters_.dropped_full.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    const DurationNs left = deadline - MonotonicNowNs();
    if (left <= 0) return false;
    free_signal_.WaitFor(seen, left);
  }
}

void FrameQueue::CloseProducer() {
  closed_.store(true, std::memory_order_release);
  ready_signal_.Notify();
}

const Frame* FrameQueue::Take(DurationNs timeout_ns) {
  assert(reading_ < 0);
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  while (true) {
    const std::uint32_t seen = ready_signal_.Sequence();
    const bool closed = closed_.load(std::memory_order_acquire);
    if (!lossless_) {
      while (ready_.SizeApprox() > max_lag_) {
        auto stale = ready_.TryPop();
        if (!stale) break;
        free_.TryPush(*stale);
        counters_.dropped_stale.fetch_add(1, std::memory_order_relaxed);
        free_signal_.Notify();
      }
    }
    if (auto index = ready_.TryPop()) {
      reading_ = *index;
      counters_.taken.fetch_add(1, std::memory_order_relaxed);
      free_signal_.Notify();  // ready has room again
      return &slots_[reading_];
    }
    if (closed) return nullptr;  // closed was read before the pop: nothing more will come
    const DurationNs left = deadline - MonotonicNowNs();
    if (left <= 0) return nullptr;
    ready_signal_.WaitFor(seen, left);
  }
}

void FrameQueue::Release() {
  assert(reading_ >= 0);
  free_.TryPush(reading_);
  reading_ = -1;
  free_signal_.Notify();
}

bool FrameQueue::Drained() const {
  return closed_.load(std::memory_order_acquire) && ready_.SizeApprox() == 0;
}

}  // namespace edgecarve
