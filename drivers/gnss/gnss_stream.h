// Sources of GNSS fixes: NMEA 0183 from a serial port (or a pty / log
// file), and gpsd's JSON stream over TCP or a Unix socket.
//
// Threading: a stream is owned by one thread (the pose source's).
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/common/options.h"
#include "drivers/gnss/gnss_fix.h"
#include "drivers/gnss/line_reader.h"
#include "drivers/gnss/nmea.h"
#include "drivers/interface/camera_source.h"

namespace edgecarve {

class GnssFixStream {
 public:
  virtual ~GnssFixStream() = default;
  virtual std::string Name() const = 0;
  // Empty on success, else the reason (device and errno text).
  virtual std::string Open() = 0;
  virtual void Close() = 0;
  // kOk with *fix; kTimeout; kEndOfStream (log file done); kLost (device
  // gone: Close(), then Open() again with back-off).
  virtual ReadStatus Next(GnssFix* fix, DurationNs timeout_ns) = 0;
  // Descriptor to poll for readability, -1 when closed.
  virtual int PollFd() const = 0;
  // Corrupt or unusable input skipped so far.
  virtual std::uint64_t BadInput() const = 0;
  // Receives every input line as read (NMEA sentences, gpsd JSON), on the
  // stream's thread, e.g. to record the raw input; must not block. Streams
  // without lines ignore it.
  using LineTap = std::function<void(const std::string& line)>;
  virtual void SetLineTap(LineTap /*tap*/) {}
};

// What the line-based streams (NMEA serial, gpsd) share: the descriptor,
// line framing and the read loop that turns lines into fixes within a
// timeout, with one policy for failures and end of input.
class LineFixStream : public GnssFixStream {
 public:
  ~LineFixStream() override;
  void Close() override;
  int PollFd() const override { return fd_; }
  void SetLineTap(LineTap tap) override { tap_ = std::move(tap); }

 protected:
  explicit LineFixStream(std::size_t max_line_bytes) : reader_{-1, max_line_bytes} {}
  // Takes ownership of an open descriptor.
  void Adopt(int fd);
  // Reads lines until `on_line` fills *fix (returns true), the timeout
  // passes (kTimeout) or the input fails (kLost, logged). The end of the
  // input is kEndOfStream when `end_is_loss` is false (a log file), else a
  // loss (a serial port that hung up, a gpsd socket that closed).
  template <typename OnLine>
  ReadStatus ReadFix(DurationNs timeout_ns, bool end_is_loss, OnLine on_line);

  int fd_ = -1;
  FdLineReader reader_;
  LineTap tap_;

 private:
  ReadStatus Failed(ReadStatus st);
};

template <typename OnLine>
ReadStatus LineFixStream::ReadFix(DurationNs timeout_ns, bool end_is_loss, OnLine on_line) {
  if (fd_ < 0) return ReadStatus::kLost;
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  std::string line;
  for (;;) {
    const ReadStatus st =
        reader_.ReadLine(&line, std::max<DurationNs>(0, deadline - MonotonicNowNs()));
    if (st == ReadStatus::kLost || (st == ReadStatus::kEndOfStream && end_is_loss)) {
      return Failed(st);
    }
    if (st != ReadStatus::kOk) return st;
    if (tap_) tap_(line);
    if (on_line(line)) return ReadStatus::kOk;
  }
}

struct NmeaSerialOptions {
  std::string device;  // "/dev/ttyUSB0", a pty, or a log file of sentences
  int baud = 115200;   // 4800..921600; ignored for non-tty devices
  NmeaOptions nmea;

  void Check() const;  // throws OptionError
};

// The configurable fields (the sentence options keep their defaults).
void VisitOptions(OptionVisitor& v, NmeaSerialOptions& o);

class NmeaSerialStream final : public LineFixStream {
 public:
  explicit NmeaSerialStream(const NmeaSerialOptions& options);

  std::string Name() const override { return "nmea:" + options_.device; }
  std::string Open() override;
  ReadStatus Next(GnssFix* fix, DurationNs timeout_ns) override;
  std::uint64_t BadInput() const override {
    return assembler_.Counters().bad_sentences + reader_.OverlongLines();
  }
  const NmeaCounters& Counters() const { return assembler_.Counters(); }

 private:
  NmeaSerialOptions options_;
  bool is_tty_ = false;
  NmeaFixAssembler assembler_;
  std::uint64_t line_no_ = 0;
};

struct GpsdOptions {
  std::string host = "127.0.0.1";  // TCP host (numeric address), used when unix_socket is empty
  int port = 2947;
  std::string unix_socket;  // e.g. "/run/gpsd.sock"-style JSON socket; overrides host
  std::string device;       // gpsd device path to watch; empty = all
  // Horizontal sigma when TPV carries no "eph", by mapped fix quality, m.
  NmeaOptions quality_sigmas;

  void Check() const;  // throws OptionError
};

// The configurable fields (quality_sigmas keeps its defaults).
void VisitOptions(OptionVisitor& v, GpsdOptions& o);

class GpsdStream final : public LineFixStream {
 public:
  explicit GpsdStream(const GpsdOptions& options);

  std::string Name() const override;
  std::string Open() override;
  ReadStatus Next(GnssFix* fix, DurationNs timeout_ns) override;
  std::uint64_t BadInput() const override { return bad_ + reader_.OverlongLines(); }

 private:
  GpsdOptions options_;
  std::uint64_t bad_ = 0;
};

// Parses one gpsd JSON report; returns true with *fix for a TPV with a 2D/3D
// fix, false for other classes and no-fix TPVs. Throws InputError for
// malformed JSON or a TPV with bad fields.
bool ParseGpsdReport(const std::string& line, const std::string& where, const NmeaOptions& sigmas,
                     GnssFix* fix);

}  // namespace edgecarve
