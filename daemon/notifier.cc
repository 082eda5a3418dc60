#include "daemon/notifier.h"

#include <systemd/sd-daemon.h>
#include <unistd.h>

#include "core/common/log.h"

namespace edgecarve {

SystemdNotifier::SystemdNotifier() {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    watchdog_interval_ns_ = static_cast<DurationNs>(usec) * kNanosPerMicro;
  }
}

void SystemdNotifier::Ready(const std::string& status) {
  sd_notifyf(0, "READY=1\nSTATUS=%s\nMAINPID=%lu", status.c_str(),
             static_cast<unsigned long>(getpid()));
}

void SystemdNotifier::Status(const std::string& status) {
  sd_notifyf(0, "STATUS=%s", status.c_str());
}

void SystemdNotifier::Stopping(const std::string& status) {
  sd_notifyf(0, "STOPPING=1\nSTATUS=%s", status.c_str());
}

void SystemdNotifier::Tick(std::uint64_t progress, TimestampNs now_ns) {
  if (!WatchdogEnabled() || now_ns - last_ping_ns_ < PingInterval()) return;
  if (have_progress_ && progress == last_progress_) {
    if (withheld_++ == 0) {
      EC_LOG(kError, "watchdog") << "the core made no progress: withholding watchdog pings";
    }
    last_ping_ns_ = now_ns;
    return;
  }
  have_progress_ = true;
  last_progress_ = progress;
  last_ping_ns_ = now_ns;
  sd_notify(0, "WATCHDOG=1");
  ++pings_;
}

}  // namespace edgecarve
