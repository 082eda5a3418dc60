// Recorded CAN and NMEA logs as live inputs of the daemon, on its clock.
//
// A log carries the time of the recording (candump: the kernel receive
// time; NMEA: the receiver's UTC epochs). Replayed next to a live camera,
// every record is shifted by one constant, shift_ns = anchor - log_start,
// and (when paced) released only when the daemon's CLOCK_REALTIME reaches
// its shifted time, exactly as the live bus or receiver would deliver it.
// All log inputs of a daemon share the shift, so a CAN and an NMEA log made
// from the same drive stay aligned with each other, and a camera whose
// frames carry the same shifted drive times (the e2e fixtures) lines up.
//
// Pacing uses a timerfd armed at the next record's due time: PollFd() is
// that timerfd, so FusedPoseSource's poll() sleeps exactly until a record
// is due (a regular file is always "readable" and would make it spin).
//
// Threading: owned by the pose source's thread, like the wrapped input.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "core/common/options.h"
#include "drivers/can/can_input.h"
#include "drivers/gnss/gnss_stream.h"

namespace edgecarve {

// A recorded log used as a live input (the nmea_log and candump_log
// backends; tests, bench rigs).
struct LogFileOptions {
  std::string path;
  // candump logs: only frames logged on this interface ("" = all of them).
  std::string interface;

  void Check() const;  // throws OptionError
};

void VisitOptions(OptionVisitor& v, LogFileOptions& o);

struct LogReplayTiming {
  DurationNs shift_ns = 0;  // added to every record time
  bool pace = true;         // false: records as fast as they are read (shifted only)
};

// Sleeps (through a timerfd) until a CLOCK_REALTIME instant.
class ReplayPacer {
 public:
  ReplayPacer();
  ~ReplayPacer();
  ReplayPacer(const ReplayPacer&) = delete;
  ReplayPacer& operator=(const ReplayPacer&) = delete;

  // True when `due_realtime_ns` has come; otherwise arms the timer and
  // waits up to timeout_ns for it, then answers again.
  bool Due(TimestampNs due_realtime_ns, DurationNs timeout_ns);
  int Fd() const { return fd_; }

 private:
  int fd_ = -1;
  TimestampNs armed_ns_ = -1;
};

// A candump log (CandumpLogInput) replayed on the daemon clock.
class ReplayedCandumpInput final : public CanFrameInput {
 public:
  ReplayedCandumpInput(std::string path, std::string interface_filter, LogReplayTiming timing);

  std::string Name() const override { return inner_.Name(); }
  std::string Open() override;
  void Close() override;
  ReadStatus Next(CanFrame* frame, DurationNs timeout_ns) override;
  int PollFd() const override { return timing_.pace ? pacer_.Fd() : -1; }
  std::uint64_t BadInput() const override { return inner_.BadInput(); }

 private:
  CandumpLogInput inner_;
  LogReplayTiming timing_;
  ReplayPacer pacer_;
  std::optional<CanFrame> pending_;
};

// An NMEA log file (NmeaSerialStream on a regular file) replayed on the
// daemon clock.
class ReplayedNmeaLogStream final : public GnssFixStream {
 public:
  ReplayedNmeaLogStream(const NmeaSerialOptions& options, LogReplayTiming timing);

  std::string Name() const override { return "nmea-log:" + path_; }
  std::string Open() override;
  void Close() override;
  ReadStatus Next(GnssFix* fix, DurationNs timeout_ns) override;
  int PollFd() const override { return timing_.pace ? pacer_.Fd() : -1; }
  std::uint64_t BadInput() const override { return inner_.BadInput(); }
  void SetLineTap(LineTap tap) override { inner_.SetLineTap(std::move(tap)); }
  const NmeaCounters& Counters() const { return inner_.Counters(); }

 private:
  std::string path_;
  NmeaSerialStream inner_;
  LogReplayTiming timing_;
  ReplayPacer pacer_;
  std::optional<GnssFix> pending_;
};

// Time of the first record, to anchor the shift (nullopt: no record).
// Throw InputError when the file cannot be read.
std::optional<TimestampNs> FirstCandumpTime(const std::string& path,
                                            const std::string& interface_filter);
std::optional<TimestampNs> FirstNmeaFixTime(const NmeaSerialOptions& options);

}  // namespace edgecarve
