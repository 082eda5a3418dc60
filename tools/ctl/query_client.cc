#include "tools/ctl/query_client.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/common/error.h"

namespace edgecarve {

QueryClient::~QueryClient() {
  if (fd_ >= 0) close(fd_);
}

void QueryClient::Connect(const std::string& socket_path, DurationNs timeout_ns) {
  path_ = socket_path;
  sockaddr_un address{};
  if (socket_path.size() >= sizeof address.sun_path) throw InputError(path_, "path too long");
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, socket_path.c_str(), socket_path.size() + 1);
  fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw InputError(path_, "socket: " + ErrnoText(errno));
  if (connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    throw InputError(path_, "cannot connect: " + ErrnoText(errno));
  }
  const std::optional<std::string> banner = ReadLine(timeout_ns);
  if (!banner) throw InputError(path_, "no VERSION banner from the daemon");
  banner_ = *banner;
}

void QueryClient::Send(const std::string& request) {
  const std::string line = request + "\n";
  std::size_t sent = 0;
  while (sent < line.size()) {
    const ssize_t n = send(fd_, line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path_, "send: " + ErrnoText(errno));
    }
    sent += static_cast<std::size_t>(n);
  }
}

bool QueryClient::Fill(DurationNs timeout_ns) {
  pollfd fd{fd_, POLLIN, 0};
  const int timeout_ms = timeout_ns < 0 ? -1 : static_cast<int>(timeout_ns / kNanosPerMilli);
  const int ready = poll(&fd, 1, timeout_ms);
  if (ready == 0) return false;
  if (ready < 0) {
    if (errno == EINTR) return true;
    throw InputError(path_, "poll: " + ErrnoText(errno));
  }
  char chunk[65536];
  const ssize_t n = recv(fd_, chunk, sizeof chunk, 0);
  if (n == 0) throw InputError(path_, "the daemon closed the connection");
  if (n < 0) {
    if (errno == EINTR || errno == EAGAIN) return true;
    throw InputError(path_, "recv: " + ErrnoText(errno));
  }
  buffer_.append(chunk, static_cast<std::size_t>(n));
  return true;
}

std::optional<std::string> QueryClient::ReadLine(DurationNs timeout_ns) {
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  while (true) {
    const std::size_t newline = buffer_.find('\n');
    if (newline != std::string::npos) {
      std::string line = buffer_.substr(0, newline);
      buffer_.erase(0, newline + 1);
      return line;
    }
    const DurationNs left = timeout_ns < 0 ? -1 : deadline - MonotonicNowNs();
    if (timeout_ns >= 0 && left <= 0) return std::nullopt;
    if (!Fill(left)) return std::nullopt;
  }
}

std::string QueryClient::ReadBytes(std::size_t count, DurationNs timeout_ns) {
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  while (buffer_.size() < count) {
    const DurationNs left = deadline - MonotonicNowNs();
    if (left <= 0 || !Fill(left)) {
      throw InputError(path_, "timed out after " + std::to_string(buffer_.size()) + " of " +
                                  std::to_string(count) + " bytes");
    }
  }
  std::string bytes = buffer_.substr(0, count);
  buffer_.erase(0, count);
  return bytes;
}

}  // namespace edgecarve
