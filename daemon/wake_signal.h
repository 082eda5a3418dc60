// Sleep/wake-up for lock-free queues: a futex on a sequence counter.
//
// The data path stays lock-free: Notify() is one atomic increment plus a
// FUTEX_WAKE syscall only when a waiter announced itself. Waiters re-check
// their condition after WaitFor() returns (spurious wake-ups are allowed).
// Usage by a waiter:  auto seen = s.Sequence(); if (!ready()) s.WaitFor(seen, t);
// Any number of threads may notify or wait.
#pragma once

#include <atomic>
#include <cstdint>

#include "core/common/time.h"

namespace edgecarve {

class WakeSignal {
 public:
  std::uint32_t Sequence() const { return sequence_.load(std::memory_order_acquire); }
  // Returns when Notify() was called after `seen` was read, or after timeout.
  void WaitFor(std::uint32_t seen, DurationNs timeout_ns);
  void Notify();

 private:
  std::atomic<std::uint32_t> sequence_{0};
  std::atomic<std::uint32_t> waiters_{0};
};

}  // namespace edgecarve
