#include "daemon/chunk_store.h"

#include <algorithm>

#include "core/common/error.h"
#include "core/common/log.h"

namespace edgecarve {
namespace {

std::shared_ptr<RetiredChunk> OnDisk(const MapStorage& storage, const FrozenPiece& piece) {
  auto entry = std::make_shared<RetiredChunk>();
  entry->index = piece.chunk;
  entry->run = piece.run;
  entry->first_version = 1;  // in every view of this run
  entry->path = storage.Directory() / piece.file;
  entry->vertices = piece.vertices;
  entry->triangles = piece.triangles;
  entry->has_tile = true;
  entry->tile_x = piece.tile.x;
  entry->tile_y = piece.tile.y;
  entry->tile_m = storage.Map().tile_m;
  entry->tile_xz = storage.Map().frame == "kitti_odometry";
  return entry;
}

}  // namespace

ChunkStore::ChunkStore(MapStorage* storage)
    : storage_(storage), next_index_(storage->FirstChunk()) {
  for (const FrozenPiece& piece : storage_->Frozen()) chunks_.push_back(OnDisk(*storage_, piece));
}

void ChunkStore::Append(TriangleMesh chunk) {
  // What an earlier run froze already along the seam of a carried-on map.
  if (!storage_->CarriedSeam().empty()) chunk = WithoutTriangles(chunk, storage_->CarriedSeam());
  auto entry = std::make_shared<RetiredChunk>();
  entry->vertices = chunk.vertices.size();
  entry->triangles = chunk.triangles.size();
  entry->mesh = std::make_shared<const TriangleMesh>(std::move(chunk));
  entry->run = storage_->Run();
  std::lock_guard<std::mutex> lock(mutex_);
  entry->index = next_index_++;
  entry->first_version = published_version_ + 1;
  chunks_.push_back(std::move(entry));
}

int ChunkStore::WritePending() {
  std::vector<std::shared_ptr<const RetiredChunk>> pending;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& c : chunks_) {
      if (c->path.empty()) pending.push_back(c);
    }
  }
  int written = 0;
  for (const auto& chunk : pending) {
    std::vector<std::shared_ptr<const RetiredChunk>> replacement;
    if (storage_->BudgetReached()) {
      storage_->CountNotStored(chunk->triangles);
      EC_LOG(kDebug, "chunks") << "chunk " << chunk->index << " (" << chunk->triangles
                               << " triangles) not stored: disk budget reached";
    } else {
      std::vector<FrozenPiece> pieces;
      try {
        const std::vector<nlohmann::json> records =
            WriteChunkPieces(storage_->Directory(), storage_->Map(), storage_->Run(),
                             storage_->Run(), chunk->index, *chunk->mesh, &pieces);
        // Only a journal record makes the pieces part of the map, and only
        // files already durable are named (WriteChunkPieces fsyncs them).
        if (!records.empty()) storage_->Journal().Append(records);
      } catch (const InputError& e) {
        write_failures_.fetch_add(1);
        EC_LOG(kWarning, "chunks")
            << "keeping chunk " << chunk->index << " in memory: " << e.what();
        continue;
      }
      for (const auto& piece : pieces) {
        auto entry = OnDisk(*storage_, piece);
        entry->first_version = chunk->first_version;  // the same surface, already published
        replacement.push_back(std::move(entry));
        storage_->AddBytes(static_cast<std::int64_t>(
            std::filesystem::file_size(storage_->Directory() / piece.file)));
      }
      if (!pieces.empty()) chunks_written_.fetch_add(1);  // what the journal now names
      ++written;
      EC_LOG(kDebug, "chunks") << "chunk " << chunk->index << " written: " << chunk->triangles
                               << " triangles in " << pieces.size() << " tile piece(s)";
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = std::find(chunks_.begin(), chunks_.end(), chunk);
    if (it == chunks_.end()) continue;
    const auto at = chunks_.erase(it);
    chunks_.insert(at, replacement.begin(), replacement.end());
  }
  return written;
}

std::uint64_t ChunkStore::NextIndex() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_index_;
}

std::vector<std::shared_ptr<const RetiredChunk>> ChunkStore::Chunks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return chunks_;
}

std::vector<std::shared_ptr<const RetiredChunk>> ChunkStore::ChunksForView(std::uint64_t version) {
  std::lock_guard<std::mutex> lock(mutex_);
  published_version_ = version;
  return chunks_;
}

std::uint64_t ChunkStore::PendingChunks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& c : chunks_) n += c->path.empty() ? 1 : 0;
  return n;
}

}  // namespace edgecarve
