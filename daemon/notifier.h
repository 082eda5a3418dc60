// systemd notifications (sd_notify): READY, STATUS, WATCHDOG, STOPPING.
//
// The watchdog is fed only while the core makes progress: Tick() is called
// from the main loop with the core's heartbeat counter and sends WATCHDOG=1
// at half the WATCHDOG_USEC interval only when the counter moved since the
// previous ping. A core stuck in a frame (or deadlocked) stops the pings and
// systemd restarts the service. Without NOTIFY_SOCKET every call is a no-op.
// Threading: owned by the main thread.
#pragma once

#include <cstdint>
#include <string>

#include "core/common/time.h"

namespace edgecarve {

class SystemdNotifier {
 public:
  SystemdNotifier();

  bool WatchdogEnabled() const { return watchdog_interval_ns_ > 0; }
  // Half of WATCHDOG_USEC: how often Tick() should run at least.
  DurationNs PingInterval() const { return watchdog_interval_ns_ / 2; }

  void Ready(const std::string& status);
  void Status(const std::string& status);
  void Stopping(const std::string& status);
  // Pings when due and `progress` changed since the last ping.
  void Tick(std::uint64_t progress, TimestampNs now_ns);

  std::uint64_t Pings() const { return pings_; }
  std::uint64_t Withheld() const { return withheld_; }

 private:
  DurationNs watchdog_interval_ns_ = 0;
  TimestampNs last_ping_ns_ = 0;
  std::uint64_t last_progress_ = 0;
  bool have_progress_ = false;
  std::uint64_t pings_ = 0;
  std::uint64_t withheld_ = 0;
};

}  // namespace edgecarve
