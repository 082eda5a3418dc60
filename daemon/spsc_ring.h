// Bounded single-producer single-consumer ring, lock-free and wait-free.
//
// Exact capacity (any N >= 1; one spare element internally so full and empty
// differ). The producer owns tail_, the consumer head_; each publishes its
// index with a release store and reads the other's with an acquire load, so
// an element's contents are visible to the consumer before its index is.
// Each side caches the other's index to avoid touching its cache line on
// every call. Threading: exactly one producer thread calls TryPush, exactly
// one consumer thread calls TryPop/Front; SizeApprox from any thread.
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <new>
#include <optional>
#include <utility>
#include <vector>

namespace edgecarve {

template <typename T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity) : slots_(capacity + 1), capacity_(capacity) {
    assert(capacity >= 1);
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  std::size_t Capacity() const { return capacity_; }

  // Producer only. False (and `value` untouched) when full.
  bool TryPush(T value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t next = Next(tail);
    if (next == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (next == head_cache_) return false;
    }
    slots_[tail] = std::move(value);
    tail_.store(next, std::memory_order_release);
    return true;
  }

  // Consumer only. Empty optional when empty.
  std::optional<T> TryPop() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return std::nullopt;
    }
    std::optional<T> value(std::move(slots_[head]));
    head_.store(Next(head), std::memory_order_release);
    return value;
  }

  // Consumer only: the oldest element without removing it, or nullptr.
  const T* Front() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return nullptr;
    }
    return &slots_[head];
  }

  // Any thread; exact when called by the producer or consumer while the other
  // side is idle, otherwise a snapshot that may be stale by one operation.
  std::size_t SizeApprox() const {
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return tail >= head ? tail - head : tail + slots_.size() - head;
  }
  bool EmptyApprox() const { return SizeApprox() == 0; }

 private:
  std::size_t Next(std::size_t index) const { return index + 1 == slots_.size() ? 0 : index + 1; }

  static constexpr std::size_t kLine = 64;  // x86-64/aarch64 cache line

  std::vector<T> slots_;
  const std::size_t capacity_;
  alignas(kLine) std::atomic<std::size_t> head_{0};  // written by the consumer
  std::size_t tail_cache_ = 0;                       // consumer's copy of tail_
  alignas(kLine) std::atomic<std::size_t> tail_{0};  // written by the producer
  std::size_t head_cache_ = 0;                       // producer's copy of head_
};

}  // namespace edgecarve
