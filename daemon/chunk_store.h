// Disk-backed store of the retired (frozen) surface, so the daemon's memory
// plateaus however long the drive: the carving back-end hands over regions
// far behind the vehicle; the snapshot thread splits each by tile and writes
// the pieces durably (daemon/state/map_state.h), then names them in the
// journal, and only then drops the chunk from memory and reports it written.
// The frozen surface of earlier runs of the same map (MapStorage::Frozen())
// is listed too, so views, ?MESH and snapshots cover the whole map. Nothing
// on disk is ever removed.
//
// While the disk budget is reached (MapStorage::BudgetReached) a retired
// chunk is not stored: it is counted and dropped from memory.
// Threading: Append() from the back-end thread (O(1) under a mutex that is only
// contended when a chunk is being recorded as written); WritePending() from
// the snapshot thread, which does the disk I/O off the core; Chunks() from
// any thread. A chunk that fails to write stays in memory and is retried.
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <vector>

#include "daemon/map_storage.h"
#include "daemon/map_view.h"

namespace edgecarve {

class ChunkStore {
 public:
  explicit ChunkStore(MapStorage* storage);

  void Append(TriangleMesh chunk);
  // Stores the chunks still only in memory; returns how many were stored.
  int WritePending();
  std::vector<std::shared_ptr<const RetiredChunk>> Chunks() const;
  // The number the next appended chunk gets: all chunks below it are appended.
  std::uint64_t NextIndex() const;
  // The chunks for the view of `version` (the core's publication): a chunk
  // appended after this call gets first_version = version + 1, the version
  // of the first view that can hold it. Versions must increase.
  std::vector<std::shared_ptr<const RetiredChunk>> ChunksForView(std::uint64_t version);

  std::uint64_t WriteFailures() const { return write_failures_.load(); }
  std::uint64_t PendingChunks() const;
  std::uint64_t ChunksWritten() const { return chunks_written_.load(); }
  const std::filesystem::path& Directory() const { return storage_->Directory(); }
  MapStorage* Storage() const { return storage_; }

 private:
  MapStorage* storage_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const RetiredChunk>> chunks_;
  std::uint64_t next_index_ = 1;
  std::uint64_t published_version_ = 0;  // of the last ChunksForView
  std::atomic<std::uint64_t> write_failures_{0};
  std::atomic<std::uint64_t> chunks_written_{0};
};

}  // namespace edgecarve
