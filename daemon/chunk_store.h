// Disk-backed store of the retired (frozen) surface, so the daemon's memory
// plateaus however long the drive: the carving back-end hands over regions
// far behind the vehicle, they are appended here as numbered binary PLY files
// ("<dir>/chunk-000001.ply", written atomically) and dropped from memory.
//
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

#include "daemon/map_view.h"

namespace edgecarve {

class ChunkStore {
 public:
  // Creates `dir`; chunk files of an earlier run are removed (the earlier
  // run's final snapshot already contains them). Throws InputError.
  explicit ChunkStore(std::filesystem::path dir);

  void Append(TriangleMesh chunk);
  // Writes the chunks still only in memory; returns how many were written.
  int WritePending();
  std::vector<std::shared_ptr<const RetiredChunk>> Chunks() const;

  std::uint64_t WriteFailures() const { return write_failures_.load(); }
  std::uint64_t PendingChunks() const;
  const std::filesystem::path& Directory() const { return dir_; }

 private:
  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const RetiredChunk>> chunks_;
  std::uint64_t next_index_ = 1;
  std::atomic<std::uint64_t> write_failures_{0};
};

}  // namespace edgecarve
