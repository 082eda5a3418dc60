#include "drivers/fusion/log_replay.h"

#include <poll.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {

void LogFileOptions::Check() const {
  if (path.empty()) throw BadOption("path", path, "must name the log file");
}

void VisitOptions(OptionVisitor& v, LogFileOptions& o) {
  v.Field("path", o.path);
  v.Field("interface", o.interface);
}
namespace {

// Next() of both replayed logs: reads the next record of `inner` without
// waiting (when pacing, the wait is the pacer's), shifts it onto the daemon
// clock and holds it in *pending until it is due.
template <typename Inner, typename Record>
ReadStatus NextReplayed(Inner& inner, const LogReplayTiming& timing, ReplayPacer& pacer,
                        std::optional<Record>* pending, Record* out, DurationNs timeout_ns) {
  if (!*pending) {
    Record r;
    const ReadStatus st = inner.Next(&r, 0);
    if (st != ReadStatus::kOk) return st;
    r.time_ns += timing.shift_ns;
    *pending = r;
  }
  if (timing.pace && !pacer.Due((*pending)->time_ns, timeout_ns)) return ReadStatus::kTimeout;
  *out = **pending;
  pending->reset();
  return ReadStatus::kOk;
}

}  // namespace

ReplayPacer::ReplayPacer() {
  fd_ = timerfd_create(CLOCK_REALTIME, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd_ < 0) {
    EC_LOG(kError, "replay") << "timerfd_create: " << ErrnoText(errno);
  }
}

ReplayPacer::~ReplayPacer() {
  if (fd_ >= 0) close(fd_);
}

bool ReplayPacer::Due(TimestampNs due_realtime_ns, DurationNs timeout_ns) {
  if (RealtimeNowNs() >= due_realtime_ns) return true;
  if (fd_ < 0) return RealtimeNowNs() >= due_realtime_ns;  // degraded: callers poll by timeout
  if (armed_ns_ != due_realtime_ns) {
    // Re-arming also resets the expiry count, so the fd stops being readable
    // for a record already delivered.
    itimerspec spec{};
    spec.it_value.tv_sec = due_realtime_ns / kNanosPerSecond;
    spec.it_value.tv_nsec = due_realtime_ns % kNanosPerSecond;
    if (timerfd_settime(fd_, TFD_TIMER_ABSTIME, &spec, nullptr) != 0) {
      EC_LOG(kError, "replay") << "timerfd_settime: " << ErrnoText(errno);
      return true;  // never stall a replay on a timer failure
    }
    armed_ns_ = due_realtime_ns;
  }
  if (timeout_ns > 0) {
    pollfd p{fd_, POLLIN, 0};
    poll(&p, 1, static_cast<int>((timeout_ns + kNanosPerMilli - 1) / kNanosPerMilli));
  }
  return RealtimeNowNs() >= due_realtime_ns;
}

ReplayedCandumpInput::ReplayedCandumpInput(std::string path, std::string interface_filter,
                                           LogReplayTiming timing)
    : inner_(std::move(path), std::move(interface_filter)), timing_(timing) {}

std::string ReplayedCandumpInput::Open() {
  pending_.reset();
  return inner_.Open();
}

void ReplayedCandumpInput::Close() {
  pending_.reset();
  inner_.Close();
}

ReadStatus ReplayedCandumpInput::Next(CanFrame* frame, DurationNs timeout_ns) {
  return NextReplayed(inner_, timing_, pacer_, &pending_, frame, timeout_ns);
}

ReplayedNmeaLogStream::ReplayedNmeaLogStream(const NmeaSerialOptions& options,
                                             LogReplayTiming timing)
    : path_(options.device), inner_(options), timing_(timing) {}

std::string ReplayedNmeaLogStream::Open() {
  pending_.reset();
  return inner_.Open();
}

void ReplayedNmeaLogStream::Close() {
  pending_.reset();
  inner_.Close();
}

ReadStatus ReplayedNmeaLogStream::Next(GnssFix* fix, DurationNs timeout_ns) {
  return NextReplayed(inner_, timing_, pacer_, &pending_, fix, timeout_ns);
}

std::optional<TimestampNs> FirstCandumpTime(const std::string& path,
                                            const std::string& interface_filter) {
  CandumpLogInput in(path, interface_filter);
  if (const std::string e = in.Open(); !e.empty()) throw InputError("", e);
  CanFrame f;
  if (in.Next(&f, 0) != ReadStatus::kOk) return std::nullopt;
  return f.time_ns;
}

std::optional<TimestampNs> FirstNmeaFixTime(const NmeaSerialOptions& options) {
  NmeaSerialStream in(options);
  if (const std::string e = in.Open(); !e.empty()) throw InputError("", e);
  GnssFix fix;
  if (in.Next(&fix, 0) != ReadStatus::kOk) return std::nullopt;
  return fix.time_ns;
}

}  // namespace edgecarve
