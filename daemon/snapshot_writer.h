// Writes map snapshots from its own low-priority thread.
//
// Every `period_s` (when the map changed), on Request() and on WriteNow(),
// the live part of the latest published MapView is written as
// "<dir>/mesh-NNNNNN.ply" (atomically, see daemon/state/atomic_file.h), named
// in the journal (a "live" record: a restart freezes it), the symlink
// "<dir>/latest.ply" is pointed at it, and this run's numbered snapshots
// beyond the newest `keep` are deleted (earlier runs' are never touched).
// The frozen surface is not rewritten: it is already on disk in tiles, so a
// snapshot costs time and bytes proportional to the live part. Numbers
// continue after the highest one already in the directory, so a restart
// never overwrites a map. The thread also writes the retired chunks the core
// handed to the ChunkStore. The core is never blocked: it only publishes an
// immutable view; all encoding and I/O happen here.
// Threading: Start/Stop/WriteNow from the owner (main) thread; Request and
// Stats from any thread; the listener runs on the snapshot thread.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "daemon/chunk_store.h"
#include "daemon/map_view.h"
#include "daemon/options.h"

namespace edgecarve {

struct SnapshotEvent {
  std::uint64_t sequence = 0;
  std::filesystem::path path;
  TimestampNs time_ns = 0;  // sensor time of the map
  std::uint64_t frames = 0;
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
  std::uint64_t bytes = 0;
  DurationNs duration_ns = 0;  // encoding + I/O
};

struct SnapshotStats {
  std::uint64_t written = 0;
  std::uint64_t failures = 0;
  std::optional<SnapshotEvent> last;
};

class SnapshotWriter {
 public:
  using ViewProvider = std::function<std::shared_ptr<const MapView>()>;
  using Listener = std::function<void(const SnapshotEvent&)>;

  // Creates `dir`; throws InputError when it cannot.
  SnapshotWriter(std::filesystem::path dir, const SnapshotOptions& options, ChunkStore* chunks,
                 ViewProvider provider);
  ~SnapshotWriter();
  SnapshotWriter(const SnapshotWriter&) = delete;
  SnapshotWriter& operator=(const SnapshotWriter&) = delete;

  void SetListener(Listener listener);  // before Start()
  void Start();
  void Stop();
  void Request();
  // Writes a snapshot of the current view on the calling thread (the final
  // snapshot at exit), after stopping the thread. nullopt on failure.
  std::optional<SnapshotEvent> WriteNow();

  SnapshotStats Stats() const;
  std::filesystem::path LatestPath() const { return dir_ / "latest.ply"; }

 private:
  void Run();
  std::optional<SnapshotEvent> WriteOne(const MapView& view);
  void Prune();

  std::filesystem::path dir_;
  SnapshotOptions options_;
  ChunkStore* chunks_;
  ViewProvider provider_;
  Listener listener_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool requested_ = false;
  bool stop_ = false;
  std::uint64_t next_sequence_ = 1;
  std::uint64_t first_sequence_ = 1;  // this run's first number (rotation stays above it)
  std::uint64_t last_version_ = UINT64_MAX;
  SnapshotStats stats_;
  std::mutex write_mutex_;  // one snapshot at a time (thread vs. WriteNow)
  std::thread thread_;
};

}  // namespace edgecarve
