// Helpers for the reliability tests: a running daemon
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
#include "tests/integration/integration_support.h"

namespace edgecarve::reliability {

namespace fs = std::filesystem;
inline constexpr DurationNs kSecond = kNanosPerSecond;
inline constexpr DurationNs kMs = kNanosPerMilli;

// The raw socket client is shared with the other end-to-end tests.
using testing::RawClient;

// Connects, reads the banner and asks one request; null on any failure.
inline nlohmann::json Query(const std::string& socket_path, const std::string& request,
                            int timeout_s = 10) {
  RawClient client(socket_path, timeout_s);
  if (!client.Connected()) return nullptr;
  const std::string banner = client.Line();
  if (banner.find("\"VERSION\"") == std::string::npos) return nullptr;
  return client.Ask(request);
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

// Polls ?STATS until `done(stats)` or the timeout; returns the last reply.
template <typename Predicate>
nlohmann::json WaitForStats(const std::string& socket, DurationNs timeout, Predicate done) {
  nlohmann::json stats;
  const TimestampNs end = MonotonicNowNs() + timeout;
  while (MonotonicNowNs() < end) {
    stats = Query(socket, "?STATS;\n");
    if (!stats.is_null() && done(stats)) return stats;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return stats;
}

// Asks for a snapshot, then polls ?STATS (for up to 30 s) until the counter
// snapshots.<counter> ("written" or "failures") is at least `at_least`;
// returns the last reply, for the caller to assert on.
inline nlohmann::json RequestSnapshot(const std::string& socket, const char* counter,
                                      double at_least) {
  Query(socket, "?SNAPSHOT;\n");
  return WaitForStats(socket, 30 * kSecond, [&](const nlohmann::json& s) {
    return Number(s, {"snapshots", counter}) >= at_least;
  });
}

// A string member of a JSON object, or "" (also for null or non-objects).
inline std::string Text(const nlohmann::json& object, const char* key) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_string()) return "";
  return object[key].get<std::string>();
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

// The start of a command that runs the arguments appended to it with `dir`
// a 16 MiB tmpfs in a private mount namespace (unshare -m). Empty, with the
// reason in *why, when this machine cannot mount one (needs CAP_SYS_ADMIN).
inline std::vector<std::string> OnPrivateTmpfs(const fs::path& dir, std::string* why) {
  if (testing::RunCommand(
          "unshare -m sh -c 'mount -t tmpfs -o size=1m edgecarve-probe " + dir.string() + "'",
          why) != 0) {
    return {};
  }
  return {"/usr/bin/unshare",
          "-m",
          "/bin/sh",
          "-c",
          "mount -t tmpfs -o size=16m edgecarve-state \"$0\" && exec \"$@\"",
          dir.string()};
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
