// The system calls the V4L2 capture code makes, behind an interface so the
// state machine can be tested against a fake device (there is no V4L2 in
// the CI kernel). Semantics are exactly the syscalls': -1 / MAP_FAILED with
// errno set on failure.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>

namespace edgecarve {

class V4l2Io {
 public:
  virtual ~V4l2Io() = default;
  virtual int Open(const char* path, int flags) = 0;
  virtual int Close(int fd) = 0;
  virtual int Ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* Mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
  virtual int Munmap(void* addr, std::size_t length) = 0;
  virtual int Poll(pollfd* fds, nfds_t count, int timeout_ms) = 0;
};

// The real open/ioctl/mmap/munmap/poll/close.
std::shared_ptr<V4l2Io> SystemV4l2Io();

}  // namespace edgecarve
