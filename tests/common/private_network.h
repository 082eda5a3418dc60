// Moves a test binary into a private network namespace with only loopback,
// so that GigE camera traffic (Aravis fake cameras on 127.0.0.1) cannot reach
// a real network. Tests call it from a namespace-scope initialiser, so the
// whole binary, and any daemon child it starts, is inside before main().
// Header-only: tests/drivers/aravis and tests/integration use it.
#pragma once

#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace edgecarve::testing {

// unshare(CLONE_NEWNET) (inside a new user namespace when unprivileged), then
// lo up. False, with the reason in *error, when either step fails.
inline bool EnterPrivateNetwork(std::string* error) {
  if (unshare(CLONE_NEWNET) != 0 && unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) {
    *error = std::string("unshare(CLONE_NEWNET): ") + std::strerror(errno);
    return false;
  }
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, "lo", IFNAMSIZ - 1);
  const bool up = s >= 0 && ioctl(s, SIOCGIFFLAGS, &ifr) == 0 &&
                  (ifr.ifr_flags |= IFF_UP, ioctl(s, SIOCSIFFLAGS, &ifr) == 0);
  if (s >= 0) close(s);
  if (!up) *error = std::string("bringing lo up: ") + std::strerror(errno);
  return up;
}

}  // namespace edgecarve::testing
