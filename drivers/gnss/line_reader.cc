#include "drivers/gnss/line_reader.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>

namespace edgecarve {

bool FdLineReader::TakeLine(std::string* line) {
  for (;;) {
    const std::size_t nl = buffer_.find('\n');
    if (nl == std::string::npos) {
      if (buffer_.size() > max_) {
        // Keep discarding until the next newline ends the runaway line.
        if (!discarding_) ++overlong_;
        discarding_ = true;
        buffer_.clear();
      }
      return false;
    }
    const bool drop = discarding_ || nl > max_;
    if (drop && !discarding_) ++overlong_;
    discarding_ = false;
    if (!drop) {
      line->assign(buffer_, 0, nl);
      if (!line->empty() && line->back() == '\r') line->pop_back();
    }
    buffer_.erase(0, nl + 1);
    if (!drop) return true;
  }
}

ReadStatus FdLineReader::ReadLine(std::string* line, DurationNs timeout_ns) {
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  for (;;) {
    if (TakeLine(line)) return ReadStatus::kOk;
    const DurationNs left = deadline - MonotonicNowNs();
    pollfd p{fd_, POLLIN, 0};
    const int r =
        poll(&p, 1, left <= 0 ? 0 : static_cast<int>((left + kNanosPerMilli - 1) / kNanosPerMilli));
    if (r < 0) {
      if (errno == EINTR) continue;
      last_errno_ = errno;
      return ReadStatus::kLost;
    }
    if (r == 0) return ReadStatus::kTimeout;
    char chunk[512];
    const ssize_t n = read(fd_, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      last_errno_ = errno;
      return ReadStatus::kLost;
    }
    if (n == 0) {
      if (!buffer_.empty() && !discarding_) {  // last line without newline
        line->swap(buffer_);
        buffer_.clear();
        return ReadStatus::kOk;
      }
      return ReadStatus::kEndOfStream;
    }
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

}  // namespace edgecarve
