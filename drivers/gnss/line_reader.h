// Line framing over a file descriptor (serial port, pty, socket, file), with
// poll timeouts and a bound on line length so a noisy line cannot grow
// memory without limit.
#pragma once

#include <cstdint>
#include <string>

#include "drivers/interface/camera_source.h"

namespace edgecarve {

class FdLineReader {
 public:
  // Does not own fd. Lines longer than max_line_bytes are dropped (counted).
  FdLineReader(int fd, std::size_t max_line_bytes) : fd_(fd), max_(max_line_bytes) {}

  void Reset(int fd) {
    fd_ = fd;
    buffer_.clear();
    discarding_ = false;
  }
  // kOk with *line (without the newline); kTimeout; kEndOfStream at the end
  // of a regular file or when the peer closed; kLost on a read error (EIO
  // when a serial adapter is unplugged).
  ReadStatus ReadLine(std::string* line, DurationNs timeout_ns);

  std::uint64_t OverlongLines() const { return overlong_; }
  int LastErrno() const { return last_errno_; }

 private:
  bool TakeLine(std::string* line);

  int fd_;
  std::size_t max_;
  std::string buffer_;
  bool discarding_ = false;
  std::uint64_t overlong_ = 0;
  int last_errno_ = 0;
};

}  // namespace edgecarve
