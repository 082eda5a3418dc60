#include "drivers/can/can_socket.h"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/common/error.h"
#include "core/common/log.h"

namespace edgecarve {

CanSocketReader::CanSocketReader(int fd, std::string name) : fd_(fd), name_(std::move(name)) {
  const int on = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0) {
    EC_LOG(kWarning, "can") << name_ << ": SO_TIMESTAMP: " << ErrnoText(errno)
                            << "; using the receive clock";
  }
}

CanSocketReader::~CanSocketReader() {
  if (fd_ >= 0) close(fd_);
}

ReadStatus CanSocketReader::Read(CanFrame* frame, DurationNs timeout_ns) {
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const int timeout_ms = static_cast<int>((timeout_ns + kNanosPerMilli - 1) / kNanosPerMilli);
    const int r = poll(&p, 1, timeout_ms < 0 ? 0 : timeout_ms);
    if (r < 0) {
      if (errno == EINTR) continue;
      EC_LOG(kError, "can") << name_ << ": poll: " << ErrnoText(errno);
      return ReadStatus::kLost;
    }
    if (r == 0) return ReadStatus::kTimeout;
    if ((p.revents & POLLIN) == 0) {
      EC_LOG(kError, "can") << name_ << ": socket hung up or failed (revents " << p.revents << ")";
      return ReadStatus::kLost;
    }

    canfd_frame raw{};
    iovec iov{&raw, sizeof raw};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      EC_LOG(kError, "can") << name_ << ": recvmsg: " << ErrnoText(errno);
      return ReadStatus::kLost;
    }
    if (n == 0) {
      EC_LOG(kError, "can") << name_ << ": socket closed";
      return ReadStatus::kLost;
    }
    if ((msg.msg_flags & MSG_TRUNC) || (n != CAN_MTU && n != CANFD_MTU)) {
      ++bad_records_;
      EC_LOG(kWarning, "can") << name_ << ": skipping a " << n << "-byte record (expected "
                              << CAN_MTU << " or " << CANFD_MTU << ")";
      continue;
    }
    TimestampNs t = RealtimeNowNs();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        t = static_cast<TimestampNs>(tv.tv_sec) * kNanosPerSecond +
            static_cast<TimestampNs>(tv.tv_usec) * kNanosPerMicro;
      }
    }
    if (raw.can_id & CAN_ERR_FLAG) {
      ++error_frames_;
      EC_LOG(kWarning, "can") << name_ << ": bus error frame, class 0x" << std::hex
                              << (raw.can_id & CAN_ERR_MASK);
      continue;
    }
    const bool fd = n == CANFD_MTU;
    const std::size_t max_len = fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
    if (raw.len > max_len) {
      ++bad_records_;
      EC_LOG(kWarning, "can") << name_ << ": skipping a frame with length " << int{raw.len};
      continue;
    }
    *frame = CanFrame{};
    frame->time_ns = t;
    frame->extended = (raw.can_id & CAN_EFF_FLAG) != 0;
    frame->rtr = (raw.can_id & CAN_RTR_FLAG) != 0;
    frame->id = raw.can_id & (frame->extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    frame->fd = fd;
    frame->fd_flags = fd ? raw.flags : 0;
    frame->len = raw.len;
    std::memcpy(frame->data.data(), raw.data, raw.len);
    return ReadStatus::kOk;
  }
}

int OpenCanRawSocket(const std::string& interface_name) {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) throw InputError(interface_name, "socket(PF_CAN, CAN_RAW): " + ErrnoText(errno));
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_name.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    close(fd);
    throw InputError(interface_name, "SIOCGIFINDEX: " + ErrnoText(e));
  }
  const int on = 1;
  // FD frames are optional (classic controllers refuse), so only warn.
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
    EC_LOG(kInfo, "can") << interface_name << ": no CAN FD frames: " << ErrnoText(errno);
  }
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    close(fd);
    throw InputError(interface_name, "bind(CAN_RAW): " + ErrnoText(e));
  }
  return fd;
}

}  // namespace edgecarve
