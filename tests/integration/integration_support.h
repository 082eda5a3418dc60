// Helpers shared by the edgecarved end-to-end tests: a raw socket client, running
// edgecarvectl against the daemon's socket, reading a file whole, checking a
// PLY from the daemon, and the fixture of a daemon replaying a generated
// drive. Header-only (GoogleTest assertions inside).
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "tests/common/test_support.h"
#include "tests/integration/daemon_process.h"

namespace edgecarve::testing {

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

// `edgecarvectl --json --socket SOCKET ARGS` (ARGS: shell words, may redirect); its
// exit status, the output in *output.
inline int RunCtl(const std::string& socket, const std::string& args, std::string* output) {
  return RunCommand(
      "'" + BuiltProgram("edgecarvectl").string() + "' --json --socket '" + socket + "' " + args,
      output);
}

// The whole file (empty when it cannot be read).
inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Parses a PLY and checks its topology. `strict`: a 2-manifold (every edge
// in at most two triangles, every vertex one fan). Mid-run live meshes are
// checked for edges and orientation only, and a pinched vertex is recorded:
// the live surface comes straight from Carver::ExtractLiveMesh
// (core/carving), whose own tests own the vertex-fan invariant. `source`
// names the bytes in parse errors.
inline TriangleMesh ParseManifold(const std::string& bytes, std::uint64_t* sequence = nullptr,
                                  bool strict = true, const std::string& source = "reply") {
  std::istringstream in(bytes);
  PlyMetadata metadata;
  TriangleMesh mesh = ReadPly(in, source, &metadata);
  const TopologyReport topology = AnalyzeTopology(mesh);
  if (strict) {
    EXPECT_TRUE(topology.IsManifold()) << topology.Summary();
  } else {
    EXPECT_EQ(topology.non_manifold_edges, 0U) << topology.Summary();
    EXPECT_EQ(topology.inconsistent_edges, 0U) << topology.Summary();
    EXPECT_EQ(topology.invalid_indices, 0U) << topology.Summary();
    if (topology.non_manifold_vertices > 0) {
      ::testing::Test::RecordProperty("live_mesh_pinched_vertices",
                                      static_cast<int>(topology.non_manifold_vertices));
      std::fprintf(stderr, "note: live mesh from the back-end has %llu pinched vertices\n",
                   static_cast<unsigned long long>(topology.non_manifold_vertices));
    }
  }
  EXPECT_TRUE(metadata.origin.valid);  // the generated drives have a geodetic origin
  if (sequence != nullptr) *sequence = metadata.sequence;
  return mesh;
}

// edgecarved's arguments to replay `drive` at `rate` with the files of one
// test in `dir`: configuration dir/c.yaml, state dir/state, socket dir/q.sock.
inline std::vector<std::string> ReplayDaemonArgs(const std::filesystem::path& dir,
                                                 const std::filesystem::path& drive,
                                                 const std::string& rate) {
  return {BuiltProgram("edgecarved").string(),
          "--config",
          (dir / "c.yaml").string(),
          "--replay",
          drive.string(),
          "--state-dir",
          (dir / "state").string(),
          "--socket",
          (dir / "q.sock").string(),
          "--rate",
          rate};
}

// A PLY's bytes without its header's comment lines (origin, time, run...),
// for comparing the meshes of two runs byte for byte.
inline std::string PlyWithoutComments(const std::string& bytes) {
  const std::size_t body = bytes.find("end_header\n");
  if (body == std::string::npos) return bytes;
  std::string out;
  std::size_t at = 0;
  while (at < body) {
    const std::size_t end = bytes.find('\n', at) + 1;
    if (bytes.compare(at, 8, "comment ") != 0) out.append(bytes, at, end - at);
    at = end;
  }
  return out + bytes.substr(body);
}

// The frames a snapshot was made from ("comment edgecarve frames N"); -1 when absent.
inline long long PlyFramesComment(const std::string& bytes) {
  const std::string key = "comment edgecarve frames ";
  const std::size_t at = bytes.find(key);
  if (at == std::string::npos) return -1;
  return std::atoll(bytes.c_str() + at + key.size());
}

// One replay of a recording (or drive) at --rate max --once with the
// recording's own configuration when it has one, in `dir`; the final
// snapshot's bytes (empty when the run failed, with the log in *log).
inline std::string ReplayOnceAtMaxRate(const std::filesystem::path& drive,
                                       const std::filesystem::path& dir, std::string* log) {
  std::vector<std::string> args = {BuiltProgram("edgecarved").string()};
  if (std::filesystem::exists(drive / "config.yaml")) {
    args.insert(args.end(), {"--config", (drive / "config.yaml").string()});
  }
  args.insert(args.end(), {"--replay", drive.string(), "--state-dir", (dir / "state").string(),
                           "--socket", (dir / "q.sock").string(), "--rate", "max", "--once"});
  std::filesystem::create_directories(dir);
  ChildProcess daemon(args, {}, dir / "replay.log");
  const std::optional<int> code = daemon.Wait(240 * kNanosPerSecond);
  *log = daemon.Log();
  if (!code || *code != 0) return {};
  return ReadFile(dir / "state" / "latest.ply");
}

// The shape of the fixtures that run edgecarved in replay mode on one
// generated drive: the drive of `kFrames` frames is rendered once per test
// suite (its tests skip, with the reason, when edgecarve-sim is not built)
// and every test gets its own directory for the configuration, the state and
// the socket. A derived SetUp calls this one first and returns if IsSkipped().
template <int kFrames>
class GeneratedDriveTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new TempDir();
    drive_ = new std::filesystem::path(GenerateDrive(root_->path(), kFrames, &why_));
  }
  static void TearDownTestSuite() {
    delete drive_;
    delete root_;
    drive_ = nullptr;
    root_ = nullptr;
  }
  void SetUp() override {
    if (drive_->empty()) GTEST_SKIP() << why_;
  }

  std::string Socket() const { return (dir_ / "q.sock").string(); }
  std::filesystem::path State() const { return dir_ / "state"; }
  std::filesystem::path ConfigPath() const { return dir_ / "c.yaml"; }
  // edgecarved replaying the drive at `rate` (ReplayDaemonArgs in dir_).
  std::vector<std::string> DaemonArgs(const std::string& rate) const {
    return ReplayDaemonArgs(dir_.path(), *drive_, rate);
  }

  static inline TempDir* root_ = nullptr;
  static inline std::filesystem::path* drive_ = nullptr;
  static inline std::string why_;
  TempDir dir_;
};

}  // namespace edgecarve::testing
