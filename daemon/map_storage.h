// One run's view of the state directory: which map it adds to (resumed or
// new), its run number, the journal, and the disk budget.
//
// Open() reads the journal (daemon/state/journal.h) and either resumes the
// newest map or starts a new one (docs/DAEMON.md, "Resume rules"). When it
// resumes, the live surface of earlier runs that was never retired (each
// run's last live snapshot, without what frozen pieces already hold) becomes
// frozen surface of this run first, as its first chunks, so that it stays in
// the map however the new run goes on. Nothing in the directory is removed.
//
// Disk budget: the bytes of the state directory are counted once at Open()
// and then as files are written and pruned; BudgetReached() also looks at
// the file system's free space (statvfs, at most once a second).
// Threading: Open on the main thread; the rest from any thread.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "daemon/options.h"
#include "daemon/state/journal.h"
#include "daemon/state/map_state.h"

namespace edgecarve {

class MapStorage {
 public:
  // `wanted`: origin and frame of the source (map id ignored). `resume`:
  // continue the newest map if there is one. `adopt_origin`: a resumed map
  // keeps its own origin even if `wanted` differs (live sources, which are
  // then anchored at it); otherwise a different origin or frame starts a new
  // map. Throws InputError.
  static std::unique_ptr<MapStorage> Open(const std::filesystem::path& dir,
                                          const MapOptions& options, const MapInfo& wanted,
                                          bool resume, bool adopt_origin,
                                          const std::string& source);

  const std::filesystem::path& Directory() const { return dir_; }
  // A copy: the origin may be set later (SetOrigin) from the core thread.
  MapInfo Map() const;
  // Persists the world anchor of a map created without one (live sources
  // without a configured origin learn it at the first fix): an `origin`
  // journal record, then Map() carries it. False, and nothing written, when
  // the map has an origin already. Throws InputError when the journal
  // cannot be written.
  bool SetOrigin(const GeoOrigin& origin);
  std::uint64_t Run() const { return run_; }
  bool Resumed() const { return resumed_; }
  // Pieces of the map on disk when the run started (with this run's
  // freezing of earlier live surface), and the first chunk number left.
  const std::vector<FrozenPiece>& Frozen() const { return frozen_; }
  std::uint64_t FirstChunk() const { return first_chunk_; }
  std::uint64_t FrozenTriangles() const;

  StateJournal& Journal() { return *journal_; }

  void AddBytes(std::int64_t delta) { used_bytes_.fetch_add(delta); }
  // True while the budget is reached (or the file system nearly full); logs
  // when that starts and ends.
  bool BudgetReached();
  void CountNotStored(std::uint64_t triangles);
  nlohmann::json DiskStatus() const;
  std::string DiskStatusLine() const;  // "" while within budget

 private:
  MapStorage(std::filesystem::path dir, const MapOptions& options);

  std::filesystem::path dir_;
  MapOptions options_;
  std::unique_ptr<StateJournal> journal_;
  mutable std::mutex map_mutex_;  // guards map_.origin after Open()
  MapInfo map_;
  std::uint64_t run_ = 0;
  bool resumed_ = false;
  std::vector<FrozenPiece> frozen_;
  std::uint64_t first_chunk_ = 1;

  std::atomic<std::int64_t> used_bytes_{0};
  std::atomic<std::int64_t> free_bytes_{-1};
  std::atomic<bool> reached_{false};
  std::atomic<std::uint64_t> chunks_not_stored_{0};
  std::atomic<std::uint64_t> triangles_not_stored_{0};
  mutable std::mutex check_mutex_;
  std::int64_t last_check_ns_ = 0;
};

}  // namespace edgecarve
