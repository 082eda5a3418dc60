#include "daemon/chunk_store.h"

#include <cstdio>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/mesh/ply.h"
#include "daemon/atomic_file.h"

namespace edgecarve {

ChunkStore::ChunkStore(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code error;
  std::filesystem::create_directories(dir_, error);
  if (error) throw InputError(dir_.string(), "cannot create directory: " + error.message());
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("chunk-", 0) == 0 && entry.path().extension() == ".ply") {
      std::filesystem::remove(entry.path(), error);
    }
  }
}

void ChunkStore::Append(TriangleMesh chunk) {
  auto entry = std::make_shared<RetiredChunk>();
  entry->vertices = chunk.vertices.size();
  entry->triangles = chunk.triangles.size();
  entry->mesh = std::make_shared<const TriangleMesh>(std::move(chunk));
  std::lock_guard<std::mutex> lock(mutex_);
  entry->index = next_index_++;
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
    char name[32];
    std::snprintf(name, sizeof name, "chunk-%06llu.ply",
                  static_cast<unsigned long long>(chunk->index));
    const std::filesystem::path path = dir_ / name;
    try {
      PlyMetadata metadata;
      metadata.sequence = chunk->index;
      WriteFileAtomically(path, [&](std::ostream& out) { WritePly(*chunk->mesh, metadata, out); });
    } catch (const InputError& e) {
      write_failures_.fetch_add(1);
      EC_LOG(kWarning, "chunks") << "keeping chunk " << chunk->index << " in memory: " << e.what();
      continue;
    }
    auto on_disk = std::make_shared<RetiredChunk>(*chunk);
    on_disk->path = path;
    on_disk->mesh.reset();
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& c : chunks_) {
      if (c->index == chunk->index) c = on_disk;
    }
    ++written;
  }
  return written;
}

std::vector<std::shared_ptr<const RetiredChunk>> ChunkStore::Chunks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return chunks_;
}

std::uint64_t ChunkStore::PendingChunks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& c : chunks_) n += c->path.empty() ? 1 : 0;
  return n;
}

}  // namespace edgecarve
