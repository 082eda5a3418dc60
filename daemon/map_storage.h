// One run's view of the state directory: which map it adds to (resumed or
// new), its run number, the journal, and the disk budget.
//
// Open() reads the journal (daemon/state/journal.h) and either resumes the
// newest map or starts a new one (docs/DAEMON.md, "Resume rules"). When it
// resumes, the run goes on from the newest live snapshot: its back-end input
// (kept beside it) is handed to the back-end first (TakeCarriedInput), which
// carves that live surface again and carries it on, so the new surface
// continues the old instead of being built a second time over it. Live
// surface of earlier runs that cannot be carried on (no input kept, or
// unreadable) becomes frozen surface of this run first, as its first chunks,
// without what frozen pieces already hold, so that it stays in the map
// however the new run goes on. Nothing in the directory is removed.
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
#include <optional>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/common/map_input.h"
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
  // The live snapshot this run goes on from, if any, and its back-end input
  // (once: the input is moved out), without the points that became frozen
  // surface after it.
  const std::optional<CarriedLive>& Carries() const { return carries_; }
  std::optional<MapUpdate> TakeCarriedInput() { return std::exchange(carried_input_, {}); }
  // Frozen triangles with all corners in the carried-on input (keys as in
  // daemon/state/map_state.h): the back-end may retire them again, and the
  // chunk store leaves them out. Empty when nothing is carried on.
  const std::unordered_set<std::string>& CarriedSeam() const { return carried_seam_; }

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
  // Writes the unfrozen live surface of `run` as this run's next chunk, with
  // `freezes` in its record; `map` learns it.
  void FreezeLiveSurface(MapState* map, std::uint64_t run);

  std::filesystem::path dir_;
  MapOptions options_;
  std::unique_ptr<StateJournal> journal_;
  mutable std::mutex map_mutex_;  // guards map_.origin after Open()
  MapInfo map_;
  std::uint64_t run_ = 0;
  bool resumed_ = false;
  std::vector<FrozenPiece> frozen_;
  std::uint64_t first_chunk_ = 1;
  std::optional<CarriedLive> carries_;
  std::optional<MapUpdate> carried_input_;
  std::unordered_set<std::string> carried_seam_;

  std::atomic<std::int64_t> used_bytes_{0};
  std::atomic<std::int64_t> free_bytes_{-1};
  std::atomic<bool> reached_{false};
  std::atomic<std::uint64_t> chunks_not_stored_{0};
  std::atomic<std::uint64_t> triangles_not_stored_{0};
  mutable std::mutex check_mutex_;
  std::int64_t last_check_ns_ = 0;
};

}  // namespace edgecarve
