#include "daemon/wake_signal.h"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <ctime>

namespace edgecarve {
namespace {

// std::atomic<uint32_t> has the layout of uint32_t on Linux (checked below),
// which is what the futex syscall operates on.
static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));

std::uint32_t* Address(std::atomic<std::uint32_t>& word) {
  return reinterpret_cast<std::uint32_t*>(&word);
}

}  // namespace

void WakeSignal::WaitFor(std::uint32_t seen, DurationNs timeout_ns) {
  if (timeout_ns <= 0) return;
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  if (sequence_.load(std::memory_order_seq_cst) == seen) {
    timespec timeout{};
    timeout.tv_sec = static_cast<time_t>(timeout_ns / kNanosPerSecond);
    timeout.tv_nsec = static_cast<long>(timeout_ns % kNanosPerSecond);
    // Returns at once with EAGAIN when the sequence moved in between.
    syscall(SYS_futex, Address(sequence_), FUTEX_WAIT_PRIVATE, seen, &timeout, nullptr, 0);
  }
  waiters_.fetch_sub(1, std::memory_order_seq_cst);
}

void WakeSignal::Notify() {
  sequence_.fetch_add(1, std::memory_order_seq_cst);
  if (waiters_.load(std::memory_order_seq_cst) != 0) {
    syscall(SYS_futex, Address(sequence_), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr, nullptr, 0);
  }
}

}  // namespace edgecarve
