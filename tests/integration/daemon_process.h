// Test helpers: run edgecarved (or any program) as a child process, generate
// a small synthetic drive, read sd_notify datagrams.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/common/time.h"

namespace edgecarve::testing {

class ChildProcess {
 public:
  // argv[0] is the program path; `env` entries ("K=V") are added to ours,
  // NOTIFY_SOCKET/WATCHDOG_*/LISTEN_* are removed unless given. stdout and
  // stderr go to `log`.
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& env,
               const std::filesystem::path& log);
  ~ChildProcess();  // SIGKILLs a child still running

  pid_t Pid() const { return pid_; }
  void Signal(int signo) const;
  // Exit status, or nullopt when still running after timeout (or killed by a signal: -signo).
  std::optional<int> Wait(DurationNs timeout_ns);
  bool Running();
  std::string Log() const;

 private:
  pid_t pid_ = -1;
  std::filesystem::path log_;
  std::optional<int> status_;
};

// Renders a small drive with edgecarve-sim into `dir`; returns the drive folder.
// Empty path (with a message in *why) when edgecarve-sim is not built.
std::filesystem::path GenerateDrive(const std::filesystem::path& dir, int frames, std::string* why);

// Waits until the socket accepts a connection.
bool WaitForSocket(const std::string& path, DurationNs timeout_ns);

// A bound AF_UNIX datagram socket playing systemd's notify socket.
class NotifyListener {
 public:
  explicit NotifyListener(const std::filesystem::path& path);
  ~NotifyListener();
  // Next datagram and its arrival time (monotonic), or nullopt on timeout.
  std::optional<std::pair<TimestampNs, std::string>> Receive(DurationNs timeout_ns);
  const std::filesystem::path& Path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace edgecarve::testing
