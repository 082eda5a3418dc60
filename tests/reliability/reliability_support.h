// Helpers for the reliability tests: a raw socket client, a running daemon
// with its socket, /proc readings and PLY checks. Header-only, because only
// the tests in this folder use it.
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "tests/common/test_support.h"
#include "tests/integration/daemon_process.h"

namespace edgecarve::reliability {

namespace fs = std::filesystem;
inline constexpr DurationNs kSecond = kNanosPerSecond;
inline constexpr DurationNs kMs = kNanosPerMilli;

// Raw client with a receive timeout: every call returns (empty on failure).
class RawClient {
 public:
  explicit RawClient(const std::string& path, int timeout_s = 10) {
    fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
    timeval timeout{timeout_s, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  }
  ~RawClient() {
    if (fd_ >= 0) close(fd_);
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;
  bool Connected() const { return connected_; }
  int Fd() const { return fd_; }
  std::string Line() {
    while (true) {
      const std::size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      if (!Fill()) return {};
    }
  }
  std::string Bytes(std::size_t n) {
    while (buffer_.size() < n) {
      if (!Fill()) return {};
    }
    std::string bytes = buffer_.substr(0, n);
    buffer_.erase(0, n);
    return bytes;
  }
  bool Send(const std::string& text) {
    std::size_t sent = 0;
    while (sent < text.size()) {
      const ssize_t n = send(fd_, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }
  // One JSON reply to a request (null on failure or non-JSON).
  nlohmann::json Ask(const std::string& request) {
    if (!Send(request)) return nullptr;
    const std::string line = Line();
    nlohmann::json reply = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    return reply.is_discarded() ? nlohmann::json() : reply;
  }

 private:
  bool Fill() {
    char chunk[65536];
    const ssize_t n = recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) return false;
    buffer_.append(chunk, static_cast<std::size_t>(n));
    return true;
  }
  int fd_ = -1;
  bool connected_ = false;
  std::string buffer_;
};

// Connects, reads the banner and asks one request; null on any failure.
inline nlohmann::json Query(const std::string& socket_path, const std::string& request,
                            int timeout_s = 10) {
  RawClient client(socket_path, timeout_s);
  if (!client.Connected()) return nullptr;
  const std::string banner = client.Line();
  if (banner.find("\"VERSION\"") == std::string::npos) return nullptr;
  return client.Ask(request);
}

// A string member of a JSON object, or "" (also for null or non-objects).
inline std::string Text(const nlohmann::json& object, const char* key) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_string()) return "";
  return object[key].get<std::string>();
}

// A JSON number at a path such as {"frames","processed"}, or -1.
inline double Number(const nlohmann::json& object, std::initializer_list<const char*> keys) {
  const nlohmann::json* node = &object;
  for (const char* key : keys) {
    if (!node->is_object() || !node->contains(key)) return -1;
    node = &(*node)[key];
  }
  return node->is_number() ? node->get<double>() : -1;
}

// "VmRSS:" and other "Name: value kB" fields of /proc/<pid>/status, in kB (-1 if absent).
inline long ProcStatusKb(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

inline int OpenFds(pid_t pid) {
  std::error_code error;
  int n = 0;
  for (auto it = fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", error);
       !error && it != fs::directory_iterator(); it.increment(error)) {
    ++n;
  }
  return n;
}

// Result of checking one PLY file.
struct PlyCheck {
  bool parsed = false;
  std::string error;
  TopologyReport topology;
  PlyMetadata metadata;
  std::uint64_t non_finite_vertices = 0;
  double max_abs_coordinate = 0;
};

inline PlyCheck CheckPly(const std::string& bytes) {
  PlyCheck check;
  try {
    std::istringstream in(bytes);
    const TriangleMesh mesh = ReadPly(in, "snapshot", &check.metadata);
    check.topology = AnalyzeTopology(mesh);
    for (const auto& v : mesh.vertices) {
      if (!v.allFinite()) {
        ++check.non_finite_vertices;
      } else {
        check.max_abs_coordinate = std::max(check.max_abs_coordinate, v.cwiseAbs().maxCoeff());
      }
    }
    check.parsed = true;
  } catch (const std::exception& e) {
    check.error = e.what();
  }
  return check;
}

inline std::string ReadFileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Edge-manifold, consistently oriented, valid indices, finite vertices. A
// pinched vertex (two fans) is allowed in mid-run snapshots: the live surface
// comes from Carver::ExtractLiveMesh, whose own tests own the vertex-fan
// invariant (see tests/integration/daemon_replay_test.cc).
inline ::testing::AssertionResult IsSoundMesh(const PlyCheck& check) {
  if (!check.parsed) return ::testing::AssertionFailure() << "unparsable: " << check.error;
  const TopologyReport& t = check.topology;
  if (t.non_manifold_edges != 0 || t.inconsistent_edges != 0 || t.invalid_indices != 0 ||
      t.repeated_index_triangles != 0 || check.non_finite_vertices != 0) {
    return ::testing::AssertionFailure()
           << t.Summary() << ", non-finite vertices " << check.non_finite_vertices;
  }
  return ::testing::AssertionSuccess();
}

// The temporary files WriteFileAtomically and ReplaceSymlinkAtomically leave
// when the process dies between creating and renaming them.
inline int TemporaryFiles(const fs::path& dir) {
  int n = 0;
  std::error_code error;
  for (auto it = fs::directory_iterator(dir, error); !error && it != fs::directory_iterator();
       it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name[0] == '.' && name.find(".tmp.") != std::string::npos) ++n;
  }
  return n;
}

inline std::string DaemonConfig(const std::string& extra) {
  return "log: {progress_period_s: 1}\n" + extra;
}

}  // namespace edgecarve::reliability
