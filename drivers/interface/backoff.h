// Reconnection back-off shared by the live drivers: after a device is lost,
// attempts are spaced initial, initial*factor, ... up to max.
#pragma once

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>

#include "core/common/options.h"
#include "core/common/time.h"

namespace edgecarve {

struct BackoffOptions {
  DurationNs initial_ns = 200 * kNanosPerMilli;  // first retry delay
  DurationNs max_ns = 5 * kNanosPerSecond;       // delay cap
  double factor = 2.0;                           // growth per failed attempt

  void Check() const {  // throws OptionError
    if (initial_ns <= 0) throw BadOption("initial_ns", initial_ns, "must be > 0");
    if (max_ns < initial_ns) throw BadOption("max_ns", max_ns, "must be >= initial_ns");
    if (!(factor >= 1.0)) throw BadOption("factor", factor, "must be >= 1");
  }
};

// Not thread-safe; owned by the driver thread.
class Backoff {
 public:
  explicit Backoff(const BackoffOptions& options = {}) : options_(options) {}

  // Starts a new outage at `now`: the first attempt is due after initial_ns.
  void Start(TimestampNs now) {
    delay_ = options_.initial_ns;
    due_ = now + delay_;
  }
  bool Due(TimestampNs now) const { return now >= due_; }
  TimestampNs DueAt() const { return due_; }
  // A failed attempt at `now` pushes the next one further out.
  void Failed(TimestampNs now) {
    delay_ = std::min<DurationNs>(
        options_.max_ns, static_cast<DurationNs>(static_cast<double>(delay_) * options_.factor));
    due_ = now + delay_;
  }
  DurationNs CurrentDelay() const { return delay_; }
  // For a blocking Read() of a lost device: sleeps until the next attempt is
  // due or until `deadline`, whichever comes first. False, without sleeping,
  // when the deadline has passed (the caller times out).
  bool SleepUntilDue(TimestampNs now, TimestampNs deadline) const {
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::nanoseconds(std::min(deadline, due_) - now));
    return true;
  }

 private:
  BackoffOptions options_;
  DurationNs delay_ = 0;
  TimestampNs due_ = 0;
};

}  // namespace edgecarve
