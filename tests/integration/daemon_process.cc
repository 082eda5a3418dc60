#include "tests/integration/daemon_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/common/test_support.h"

extern char** environ;

namespace edgecarve::testing {
namespace fs = std::filesystem;

ChildProcess::ChildProcess(const std::vector<std::string>& argv,
                           const std::vector<std::string>& env, const fs::path& log)
    : log_(log) {
  std::vector<std::string> environment;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    bool drop = false;
    for (const char* prefix : {"NOTIFY_SOCKET=", "WATCHDOG_", "LISTEN_", "JOURNAL_STREAM="}) {
      if (entry.rfind(prefix, 0) == 0) drop = true;
    }
    if (!drop) environment.push_back(entry);
  }
  environment.insert(environment.end(), env.begin(), env.end());
  std::vector<char*> c_argv, c_env;
  for (const auto& a : argv) c_argv.push_back(const_cast<char*>(a.c_str()));
  c_argv.push_back(nullptr);
  for (const auto& e : environment) c_env.push_back(const_cast<char*>(e.c_str()));
  c_env.push_back(nullptr);
  pid_ = fork();
  if (pid_ == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execve(c_argv[0], c_argv.data(), c_env.data());
    _exit(127);
  }
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !status_) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

void ChildProcess::Signal(int signo) const { kill(pid_, signo); }

std::optional<int> ChildProcess::Wait(DurationNs timeout_ns) {
  if (status_) return status_;
  const TimestampNs end = MonotonicNowNs() + timeout_ns;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      return status_;
    }
    if (MonotonicNowNs() >= end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool ChildProcess::Running() { return !Wait(0).has_value(); }

std::string ChildProcess::Log() const {
  std::ifstream in(log_);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path GenerateDrive(const fs::path& dir, int frames, std::string* why) {
  const fs::path sim = BuiltProgram("edgecarve-sim");
  if (!fs::exists(sim)) {
    *why = "edgecarve-sim not built at " + sim.string();
    return {};
  }
  std::string output;
  const int rc = RunCommand("'" + sim.string() + "' --out '" + dir.string() + "' --frames " +
                                std::to_string(frames) +
                                " --width 620 --height 188 --fx 360 --fy 360 --cx 310 --cy 94"
                                " --no-lidar --no-gt-mesh --supersampling 1 --seed 3",
                            &output);
  if (rc != 0) {
    *why = "edgecarve-sim failed: " + output;
    return {};
  }
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_directory() && entry.path().filename() == "image_00") {
      return entry.path().parent_path();
    }
  }
  *why = "no drive folder under " + dir.string();
  return {};
}

bool WaitForSocket(const std::string& path, DurationNs timeout_ns) {
  const TimestampNs end = MonotonicNowNs() + timeout_ns;
  while (MonotonicNowNs() < end) {
    const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
    const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
    close(fd);
    if (ok) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

NotifyListener::NotifyListener(const fs::path& path) : path_(path) {
  fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
  if (bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd_);
    fd_ = -1;
  }
}

NotifyListener::~NotifyListener() {
  if (fd_ >= 0) close(fd_);
}

std::optional<std::pair<TimestampNs, std::string>> NotifyListener::Receive(DurationNs timeout_ns) {
  if (fd_ < 0) return std::nullopt;
  pollfd fd{fd_, POLLIN, 0};
  if (poll(&fd, 1, static_cast<int>(timeout_ns / kNanosPerMilli)) <= 0) return std::nullopt;
  char buffer[4096];
  const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
  if (n <= 0) return std::nullopt;
  return std::make_pair(MonotonicNowNs(), std::string(buffer, static_cast<std::size_t>(n)));
}

}  // namespace edgecarve::testing
