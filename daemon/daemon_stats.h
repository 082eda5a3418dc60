// Counters of the running daemon, written by the core and source threads
// and read by anyone (server, notifier, summary) without locks.
#pragma once

#include <atomic>
#include <cstdint>

#include "core/common/time.h"
#include "daemon/map_builder.h"

namespace edgecarve {

// min/mean/max of a stage duration, updated by one thread, read by any.
struct StageTimer {
  std::atomic<std::uint64_t> count{0};
  std::atomic<std::int64_t> sum_ns{0};
  std::atomic<std::int64_t> max_ns{0};
  std::atomic<std::int64_t> last_ns{0};

  void Add(DurationNs ns) {
    count.fetch_add(1, std::memory_order_relaxed);
    sum_ns.fetch_add(ns, std::memory_order_relaxed);
    last_ns.store(ns, std::memory_order_relaxed);
    if (ns > max_ns.load(std::memory_order_relaxed)) max_ns.store(ns, std::memory_order_relaxed);
  }
  double MeanMs() const {
    const std::uint64_t n = count.load(std::memory_order_relaxed);
    return n == 0 ? 0.0 : NanosToMillis(sum_ns.load(std::memory_order_relaxed)) / double(n);
  }
};

struct CoreCounters {
  std::atomic<std::uint64_t> heartbeat{0};         // loop iterations: the watchdog's progress
  std::atomic<std::uint64_t> frames_taken{0};      // frames the core took from the queue
  std::atomic<std::uint64_t> frames_processed{0};  // frames that went into the map
  std::atomic<std::uint64_t> frames_no_pose{0};    // dropped: no pose at their time
  std::atomic<std::uint64_t> frames_rejected{0};   // dropped: the core rejected them
  std::atomic<std::uint64_t> keyframes{0};
  std::atomic<std::uint64_t> budget_overruns{0};  // frames over their budget
  std::atomic<int> degrade_level{0};
  std::atomic<std::int64_t> budget_ns{0};  // current per-frame budget
  // The map builder's MapCounts, mirrored after every frame.
  EDGECARVE_MAP_COUNTS_FIELDS(EDGECARVE_STATS_ATOMIC)
  std::atomic<std::uint64_t> deferred_updates{0};
  std::atomic<std::uint64_t> poses_rejected{0};
  std::atomic<std::uint64_t> views_published{0};
  std::atomic<std::int64_t> first_frame_time_ns{0};
  std::atomic<std::int64_t> last_frame_time_ns{0};
  std::atomic<bool> finished{false};  // input ended and everything is in the map
  StageTimer frame_total;
  StageTimer pose_wait;
  StageTimer frontend;
  StageTimer backend;
  StageTimer publish;
};

}  // namespace edgecarve
