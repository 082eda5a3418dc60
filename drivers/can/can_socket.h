// The CAN_RAW receive loop: poll with a timeout, recvmsg() one struct
// can_frame (CAN_MTU) or struct canfd_frame (CANFD_MTU) per call, kernel
// receive time from SO_TIMESTAMP. The loop only needs a SOCK_SEQPACKET-like
// socket that delivers those records, which is how it is tested (an AF_UNIX
// socketpair) on machines without the kernel CAN stack.
//
// Threading: one owning thread calls Read(); counters are atomics.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "drivers/can/can_frame.h"
#include "drivers/interface/camera_source.h"

namespace edgecarve {

class CanSocketReader {
 public:
  // Takes ownership of fd and enables SO_TIMESTAMP on it. name is for
  // messages ("can0").
  CanSocketReader(int fd, std::string name);
  ~CanSocketReader();
  CanSocketReader(const CanSocketReader&) = delete;
  CanSocketReader& operator=(const CanSocketReader&) = delete;

  // kOk with *frame filled; kTimeout; kLost when the socket failed or was
  // closed by the peer (the caller re-opens with back-off). Records of any
  // other size and error frames are counted as bad input and skipped.
  ReadStatus Read(CanFrame* frame, DurationNs timeout_ns);

  int Fd() const { return fd_; }
  const std::string& Name() const { return name_; }
  std::uint64_t BadRecords() const { return bad_records_.load(); }
  std::uint64_t ErrorFrames() const { return error_frames_.load(); }

 private:
  int fd_;
  std::string name_;
  std::atomic<std::uint64_t> bad_records_{0};
  std::atomic<std::uint64_t> error_frames_{0};
};

// Opens a CAN_RAW socket bound to the interface, with CAN FD frames and
// error frames enabled. Throws InputError with the interface and errno text
// (EAFNOSUPPORT on kernels without CAN).
int OpenCanRawSocket(const std::string& interface_name);

}  // namespace edgecarve
