#include "daemon/snapshot_writer.h"

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <vector>

#include "core/carving/map_export.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "daemon/map_ply.h"
#include "daemon/state/atomic_file.h"

namespace edgecarve {
namespace {

// The number N of "mesh-N.ply", or 0 for other names.
std::uint64_t SnapshotNumber(const std::string& name) {
  unsigned long long n = 0;
  char tail[8] = {};
  if (std::sscanf(name.c_str(), "mesh-%llu.%7s", &n, tail) == 2 && std::string(tail) == "ply") {
    return n;
  }
  return 0;
}

std::string SnapshotName(std::uint64_t sequence) {
  char name[40];
  std::snprintf(name, sizeof name, "mesh-%06llu.ply", static_cast<unsigned long long>(sequence));
  return name;
}

// The back-end input kept beside snapshot `ply` (core/carving/map_export.h).
std::filesystem::path InputPathOf(const std::filesystem::path& ply) {
  return std::filesystem::path(ply).replace_extension(".input");
}

}  // namespace

SnapshotWriter::SnapshotWriter(std::filesystem::path dir, const SnapshotOptions& options,
                               ChunkStore* chunks, ViewProvider provider)
    : dir_(std::move(dir)), options_(options), chunks_(chunks), provider_(std::move(provider)) {
  std::error_code error;
  std::filesystem::create_directories(dir_, error);
  if (error) throw InputError(dir_.string(), "cannot create directory: " + error.message());
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    next_sequence_ = std::max(next_sequence_, SnapshotNumber(name) + 1);
    // A process killed while writing leaves its temporary file; without this
    // every crash during a snapshot would leave a partial map on the disk.
    if (IsAbandonedTemporary(name)) {
      std::filesystem::remove(entry.path(), error);
      EC_LOG(kInfo, "snapshot") << "removed " << entry.path().string()
                                << " (left by a process that died while writing)";
    }
  }
  // Rotation applies to this run's snapshots only: earlier runs' stay.
  first_sequence_ = next_sequence_;
}

SnapshotWriter::~SnapshotWriter() { Stop(); }

void SnapshotWriter::SetListener(Listener listener) { listener_ = std::move(listener); }

void SnapshotWriter::Start() {
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void SnapshotWriter::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SnapshotWriter::Request() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    requested_ = true;
  }
  wake_.notify_all();
}

SnapshotStats SnapshotWriter::Stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void SnapshotWriter::Run() {
  // Snapshots are background work: below the core and the drivers.
  setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 10);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options_.period_s > 0 ? options_.period_s : 3600.0));
  auto next = std::chrono::steady_clock::now() + period;
  // A snapshot is owed once the back-end has carved an earlier run's input.
  bool after_carry_on = false;
  while (true) {
    bool requested = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Wake up often enough to move retired chunks to disk promptly (and
      // to write the owed snapshot soon after the carrying on ends).
      const auto wake = std::chrono::milliseconds(after_carry_on ? 50 : 500);
      const auto until = std::min(next, std::chrono::steady_clock::now() + wake);
      wake_.wait_until(lock, until, [this] { return stop_ || requested_; });
      if (stop_) return;
      requested = requested_ || after_carry_on;
      requested_ = false;
    }
    if (chunks_ != nullptr) chunks_->WritePending();
    const bool due = options_.period_s > 0 && std::chrono::steady_clock::now() >= next;
    if (!requested && !due) continue;
    if (due) next = std::chrono::steady_clock::now() + period;
    std::shared_ptr<const MapView> view = provider_();
    if (!view) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!requested && view->version == last_version_) continue;  // nothing new to write
    }
    // Not this run's map yet: the earlier run's snapshot holds it until the
    // back-end has carved it again.
    after_carry_on = view->carrying_on;
    if (after_carry_on) continue;
    std::lock_guard<std::mutex> write_lock(write_mutex_);
    WriteOne(*view);
  }
}

std::optional<SnapshotEvent> SnapshotWriter::WriteNow() {
  Stop();
  if (chunks_ != nullptr) chunks_->WritePending();
  std::shared_ptr<const MapView> view = provider_();
  // A view still carrying an earlier run on is not this run's map (the core
  // finishes that before its last view, so only a stop during start-up).
  if (!view || view->carrying_on) return std::nullopt;
  std::lock_guard<std::mutex> write_lock(write_mutex_);
  return WriteOne(*view);
}

std::optional<SnapshotEvent> SnapshotWriter::WriteOne(const MapView& view) {
  const TimestampNs start = MonotonicNowNs();
  SnapshotEvent event;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    event.sequence = next_sequence_;
  }
  event.path = dir_ / SnapshotName(event.sequence);
  event.time_ns = view.time_ns;
  event.frames = view.frames;
  event.vertices = view.Vertices();
  event.triangles = view.Triangles();
  // The snapshot holds the live part only: the frozen surface is already on
  // disk, named by the journal, so a snapshot costs what the live part costs.
  MapView live_part;
  live_part.live = view.live;
  live_part.origin = view.origin;
  live_part.frame = view.frame;
  live_part.time_ns = view.time_ns;
  live_part.frames = view.frames;
  event.vertices = live_part.Vertices();
  event.triangles = live_part.Triangles();
  MapStorage* storage = chunks_ != nullptr ? chunks_->Storage() : nullptr;
  try {
    PlyMetadata metadata = MapMetadata(view, event.sequence);
    if (storage != nullptr) {
      metadata.extra_comments.push_back("edgecarve live map " + std::to_string(storage->Map().map) +
                                        " run " + std::to_string(storage->Run()));
    }
    // The input first: a record names files that are both durable.
    const bool keep_input = storage != nullptr && view.live_input != nullptr;
    if (keep_input) {
      WriteFileAtomically(InputPathOf(event.path), [&](std::ostream& out) {
        WriteMapInputHeader(out);
        WriteMapUpdate(*view.live_input, out);
      });
      event.bytes += std::filesystem::file_size(InputPathOf(event.path));
    }
    WriteFileAtomically(event.path,
                        [&](std::ostream& out) { WriteMapPly(live_part, metadata, out); });
    event.bytes += std::filesystem::file_size(event.path);
    if (storage != nullptr) {
      storage->AddBytes(static_cast<std::int64_t>(event.bytes));
      LiveRecord record;
      record.run = storage->Run();
      record.sequence = event.sequence;
      record.file = event.path.filename().string();
      record.triangles = event.triangles;
      record.next_chunk = view.next_chunk;
      if (keep_input) record.input = InputPathOf(event.path).filename().string();
      // Named only once durable; from here on a restart goes on from this
      // surface (or freezes it).
      storage->Journal().Append({LiveSnapshotRecord(storage->Map().map, record)});
    }
    ReplaceSymlinkAtomically(LatestPath(), event.path.filename().string());
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.failures;
    EC_LOG(kWarning, "snapshot") << "snapshot " << event.sequence << " failed: " << e.what()
                                 << " (the previous snapshot is kept)";
    return std::nullopt;
  }
  event.duration_ns = MonotonicNowNs() - start;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++next_sequence_;
    ++stats_.written;
    stats_.last = event;
    last_version_ = view.version;
  }
  Prune();
  EC_LOG(kDebug, "snapshot") << "wrote " << event.path.string() << " (" << event.triangles
                             << " triangles, " << event.bytes << " bytes, "
                             << NanosToMillis(event.duration_ns) << " ms)";
  if (listener_) listener_(event);
  return event;
}

void SnapshotWriter::Prune() {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> numbered;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, error)) {
    const std::uint64_t n = SnapshotNumber(entry.path().filename());
    if (n >= first_sequence_) numbered.emplace_back(n, entry.path());
  }
  std::sort(numbered.begin(), numbered.end());
  const std::size_t keep = static_cast<std::size_t>(options_.keep);
  if (numbered.size() <= keep) return;
  MapStorage* storage = chunks_ != nullptr ? chunks_->Storage() : nullptr;
  for (std::size_t i = 0; i + keep < numbered.size(); ++i) {
    for (const auto& path : {numbered[i].second, InputPathOf(numbered[i].second)}) {
      const auto bytes = std::filesystem::file_size(path, error);
      if (std::filesystem::remove(path, error) && storage != nullptr) {
        storage->AddBytes(-static_cast<std::int64_t>(bytes));
      }
    }
  }
  try {
    SyncDirectory(dir_);
  } catch (const InputError&) {
    // Pruning is best effort; the next snapshot retries.
  }
}

}  // namespace edgecarve
