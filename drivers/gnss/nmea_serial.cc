#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"
#include "drivers/gnss/gnss_stream.h"

namespace edgecarve {
namespace {

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      return B0;
  }
}

}  // namespace

void VisitOptions(OptionVisitor& v, NmeaSerialOptions& o) {
  v.Field("device", o.device);
  v.Field("baud", o.baud);
}

void NmeaSerialOptions::Check() const {
  if (device.empty()) throw BadOption("device", device, "must name the serial device");
  if (BaudConstant(baud) == B0) {
    throw BadOption("baud", baud, "must be a supported baud rate (4800 to 921600)");
  }
  CheckSection("nmea", nmea);
}

NmeaSerialStream::NmeaSerialStream(const NmeaSerialOptions& options)
    : LineFixStream(256), options_(options), assembler_(options.nmea) {}

std::string NmeaSerialStream::Open() {
  Close();
  fd_ = ::open(options_.device.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) return options_.device + ": open: " + ErrnoText(errno);
  is_tty_ = isatty(fd_) == 1;
  if (is_tty_) {
    // Raw 8N1 at the configured rate: no echo, no line editing, no CR/LF
    // translation; CLOCAL so a missing DCD line does not block reads.
    termios t{};
    if (tcgetattr(fd_, &t) != 0) {
      const std::string err = options_.device + ": tcgetattr: " + ErrnoText(errno);
      Close();
      return err;
    }
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    cfsetispeed(&t, BaudConstant(options_.baud));
    cfsetospeed(&t, BaudConstant(options_.baud));
    if (tcsetattr(fd_, TCSANOW, &t) != 0) {
      const std::string err = options_.device + ": tcsetattr: " + ErrnoText(errno);
      Close();
      return err;
    }
    tcflush(fd_, TCIFLUSH);  // drop the stale half-line buffered before we opened
  }
  Adopt(fd_);
  return {};
}

ReadStatus NmeaSerialStream::Next(GnssFix* fix, DurationNs timeout_ns) {
  // A serial device never ends: EOF there means the other side hung up; a
  // log file simply ends.
  return ReadFix(timeout_ns, /*end_is_loss=*/is_tty_, [&](const std::string& line) {
    ++line_no_;
    auto f = assembler_.AddLine(line, options_.device + ":" + std::to_string(line_no_));
    if (f) *fix = *f;
    return f.has_value();
  });
}

}  // namespace edgecarve
