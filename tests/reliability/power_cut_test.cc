// Write ordering under power loss: the daemon's state-directory write path
// (edgecarve-test-state-writer: MapStorage, ChunkStore, SnapshotWriter) runs
// under the power-cut shim (powercut_shim.c), which cuts at its N-th
// file-system operation, for every N in turn, dropping (or half keeping)
// what was not fsync'ed and undoing directory entries whose directory was
// not fsync'ed. After each cut the state directory must still open, hold
// everything the writer had reported durable, export, and take the next run.
#include <signal.h>

#include <fstream>
#include <set>
#include <sstream>

#include "core/carving/map_export.h"
#include "daemon/state/map_state.h"
#include "tests/reliability/reliability_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

// Runs the writer on `state`; under the shim when `cut_at` > 0. Its stdout
// in *out; the exit status.
int RunWriter(const fs::path& state, long cut_at, const std::string& mode, const fs::path& work,
              std::string* out) {
  out->clear();  // RunCommand appends
  std::string env;
  if (cut_at > 0) {
    fs::create_directories(work / "backup");
    env = "LD_PRELOAD=" + Quote(POWERCUT_SHIM_PATH) + " POWERCUT_DIR=" + Quote(state) +
          " POWERCUT_AT=" + std::to_string(cut_at) + " POWERCUT_MODE=" + mode +
          " POWERCUT_BACKUP=" + Quote(work / "backup") +
          " POWERCUT_COUNT_FILE=" + Quote(work / "count") + " ";
  }
  const std::string command = env + Quote(STATE_WRITER_PATH) + " " + Quote(state);
  return RunCommand(command, out);
}

struct Durable {
  std::set<std::pair<std::uint64_t, std::uint64_t>> chunks;  // run, chunk
  std::map<std::uint64_t, std::uint64_t> live;               // run -> newest sequence
};

Durable ParseDurable(const std::string& text) {
  Durable d;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {  // the log lines of stderr are mixed in
    char kind[16] = {};
    unsigned long long run = 0, n = 0;
    if (std::sscanf(line.c_str(), "durable %15s %llu %llu", kind, &run, &n) != 3) continue;
    if (std::string(kind) == "chunk") d.chunks.insert({run, n});
    if (std::string(kind) == "live") d.live[run] = std::max<std::uint64_t>(d.live[run], n);
  }
  return d;
}

// Everything `reported` is in the directory's map, every named file reads,
// and the export works. Empty string when so, else what is wrong.
std::string CheckState(const fs::path& state, const Durable& reported) {
  try {
    const StateDirectory dir = LoadStateDirectory(state);
    const MapState* map = FindMap(dir, 0);
    if (map == nullptr) return reported.chunks.empty() ? "" : "no map";
    std::set<std::pair<std::uint64_t, std::uint64_t>> present;
    for (const FrozenPiece& p : map->pieces) {
      present.insert({p.run, p.chunk});
      const TriangleMesh piece = ReadPlyFile(state / p.file);
      if (piece.triangles.size() != p.triangles) return p.file + ": wrong size";
    }
    for (const auto& c : reported.chunks) {
      if (present.count(c) == 0) {
        return "chunk " + std::to_string(c.second) + " of run " + std::to_string(c.first) +
               " was reported durable and is gone";
      }
    }
    for (const auto& [run, sequence] : reported.live) {
      const auto it = map->last_live.find(run);
      if (it == map->last_live.end() || it->second.sequence < sequence) {
        // Frozen by a later run is fine too.
        if (map->frozen_runs.count(run) == 0) {
          return "live snapshot " + std::to_string(sequence) + " of run " + std::to_string(run) +
                 " was reported durable and is gone";
        }
      }
    }
    for (const auto& [run, live] : map->last_live) {
      ReadPlyFile(state / live.file);
      if (live.input.empty()) continue;
      // What a restart goes on from is durable with its record.
      std::ifstream in(state / live.input);
      if (!in || ReadMapInput(in, live.input).empty()) return live.input + ": unreadable";
    }
    std::ostringstream out;
    ExportMap(state, 0, std::nullopt, out);
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

TEST(PowerCutTest, EveryCutPointLeavesAStateDirectoryThatOpensWithEverythingReported) {
  testing::TempDir dir;
  const fs::path base = dir / "base";
  std::string out;
  // An existing map (one run), so each cut run also resumes and freezes.
  ASSERT_EQ(RunWriter(base, 0, "", dir.path(), &out), 0) << out;
  // How many operations one run makes.
  {
    const fs::path probe = dir / "probe";
    fs::copy(base, probe, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    ASSERT_EQ(RunWriter(probe, 1'000'000, "drop", dir.path(), &out), 0) << out;
  }
  const long operations = std::stol(testing::ReadFile(dir / "count"));
  ASSERT_GT(operations, 20);
  int cuts = 0, lost_nothing = 0;
  for (const std::string mode : {"drop", "half"}) {
    for (long n = 1; n <= operations; ++n) {
      const fs::path state = dir / "cut";
      fs::remove_all(state);
      fs::remove_all(dir / "backup");
      fs::copy(base, state, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
      const int rc = RunWriter(state, n, mode, dir.path(), &out);
      ASSERT_EQ(rc, 86) << "cut " << n << " (" << mode << ") did not happen: " << out;
      ++cuts;
      const Durable reported = ParseDurable(out);
      const std::string problem = CheckState(state, reported);
      ASSERT_EQ(problem, "") << "after a power cut at operation " << n << " of " << operations
                             << " (" << mode << "), reported: " << out;
      // The next start opens it and works.
      std::string next;
      ASSERT_EQ(RunWriter(state, 0, "", dir.path(), &next), 0)
          << "cut " << n << " (" << mode << "): " << next;
      ASSERT_EQ(CheckState(state, ParseDurable(next)), "") << "cut " << n << " then a run";
      lost_nothing += reported.chunks.empty() ? 0 : 1;
    }
  }
  std::fprintf(stderr,
               "power cut: %ld operations per run, %d cuts (drop + half), %d after "
               "a chunk was reported durable\n",
               operations, cuts, lost_nothing);
  ::testing::Test::RecordProperty("operations", static_cast<int>(operations));
}

}  // namespace
}  // namespace edgecarve
