#include "daemon/map_storage.h"

#include <sys/statvfs.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <unordered_set>

#include "core/carving/map_export.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/time.h"
#include "core/mesh/ply.h"
#include "daemon/state/atomic_file.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kMiB = 1 << 20;
constexpr DurationNs kFreeSpaceCheckNs = kNanosPerSecond;

bool SameOrigin(const GeoOrigin& a, const GeoOrigin& b) {
  if (a.valid != b.valid) return false;
  if (!a.valid) return true;
  return std::abs(a.latitude_deg - b.latitude_deg) < 1e-9 &&
         std::abs(a.longitude_deg - b.longitude_deg) < 1e-9 &&
         std::abs(a.altitude_m - b.altitude_m) < 1e-6;
}

std::int64_t DirectoryBytes(const fs::path& dir) {
  std::int64_t bytes = 0;
  std::error_code error;
  for (auto it = fs::recursive_directory_iterator(dir, error);
       !error && it != fs::recursive_directory_iterator(); it.increment(error)) {
    std::error_code e;
    if (it->is_regular_file(e)) bytes += static_cast<std::int64_t>(it->file_size(e));
  }
  return bytes;
}

// Temporary files of piece writes a crash interrupted (the top level is
// cleaned by the SnapshotWriter): never named by the journal.
void RemoveAbandonedPieceWrites(const fs::path& tiles) {
  std::error_code error;
  for (auto it = fs::recursive_directory_iterator(tiles, error);
       !error && it != fs::recursive_directory_iterator(); it.increment(error)) {
    if (!IsAbandonedTemporary(it->path().filename().string())) continue;
    std::error_code e;
    fs::remove(it->path(), e);
    EC_LOG(kInfo, "state") << "removed " << it->path().string()
                           << " (left by a process that died while writing)";
  }
}

// The newest live snapshot of the map, when a new run can go on from it:
// its back-end input was kept and no run has frozen or carried it on since.
const LiveRecord* CarryCandidate(const MapState& map) {
  const LiveRecord* newest = nullptr;
  for (const auto& [run, live] : map.last_live) {
    if (newest == nullptr || live.journal_index > newest->journal_index) newest = &live;
  }
  if (newest == nullptr || newest->input.empty() || map.frozen_runs.count(newest->run) > 0 ||
      map.carried_runs.count(newest->run) > 0) {
    return nullptr;
  }
  return newest;
}

// The input kept with `live`, as one update, checked so that the back-end
// takes it whole (a bad file is frozen instead). Points that have become
// frozen surface since (retired after that snapshot) stay: carving them
// again keeps the live surface beside them whole, and the triangles frozen
// pieces already hold are left out of new chunks (MapStorage::CarriedSeam).
MapUpdate ReadCarriedInput(const fs::path& dir, const LiveRecord& live) {
  const fs::path path = dir / live.input;
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), std::string("cannot open: ") + std::strerror(errno));
  MapUpdate input;
  for (MapUpdate& update : ReadMapInput(in, path.string())) {
    std::move(update.cameras.begin(), update.cameras.end(), std::back_inserter(input.cameras));
    std::move(update.points.begin(), update.points.end(), std::back_inserter(input.points));
  }
  std::unordered_set<CameraId> cameras;
  for (const MapCamera& c : input.cameras) {
    if (!cameras.insert(c.id).second) {
      throw InputError(path.string(), "camera " + std::to_string(c.id) + " listed twice");
    }
    if (!c.world_from_camera.matrix().allFinite()) {
      throw InputError(path.string(), "camera " + std::to_string(c.id) + ": non-finite pose");
    }
  }
  std::unordered_set<PointId> points;
  for (const MapPoint& p : input.points) {
    if (!points.insert(p.id).second || !p.point_in_world.allFinite()) {
      throw InputError(path.string(),
                       "point " + std::to_string(p.id) + ": listed twice or non-finite");
    }
  }
  return input;
}

}  // namespace

MapInfo MapStorage::Map() const {
  std::lock_guard<std::mutex> lock(map_mutex_);
  return map_;
}

bool MapStorage::SetOrigin(const GeoOrigin& origin) {
  std::lock_guard<std::mutex> lock(map_mutex_);
  if (map_.origin.valid || !origin.valid) return false;
  journal_->Append({OriginRecord(map_.map, origin)});
  map_.origin = origin;
  EC_LOG(kInfo, "state") << "map " << map_.map << " anchored at " << origin.latitude_deg << ", "
                         << origin.longitude_deg << ", " << origin.altitude_m
                         << " (persisted in the journal)";
  return true;
}

MapStorage::MapStorage(fs::path dir, const MapOptions& options)
    : dir_(std::move(dir)), options_(options) {}

std::unique_ptr<MapStorage> MapStorage::Open(const fs::path& dir, const MapOptions& options,
                                             const MapInfo& wanted, bool resume, bool adopt_origin,
                                             const std::string& source) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw InputError(dir.string(), "cannot create directory: " + error.message());
  std::unique_ptr<MapStorage> storage(new MapStorage(dir, options));
  const StateDirectory state = LoadStateDirectory(dir);
  storage->journal_ = std::make_unique<StateJournal>(dir);
  const MapState* newest = FindMap(state, 0);
  if (resume && newest != nullptr) {
    const bool same_frame = newest->info.frame == wanted.frame;
    const bool same_origin = SameOrigin(newest->info.origin, wanted.origin);
    if (same_frame && (same_origin || adopt_origin)) {
      storage->resumed_ = true;
      if (!same_origin && newest->info.origin.valid) {
        EC_LOG(kWarning, "state") << "the map's origin " << newest->info.origin.latitude_deg << ", "
                                  << newest->info.origin.longitude_deg << ", "
                                  << newest->info.origin.altitude_m
                                  << " is kept; the configured origin is not used";
      }
    } else {
      EC_LOG(kWarning, "state") << "not resuming map " << newest->info.map << ": its "
                                << (same_frame ? "origin" : "frame")
                                << " differs from the source's; starting a new map";
    }
  }
  storage->run_ = state.next_run;
  std::vector<nlohmann::json> start;
  if (storage->resumed_) {
    storage->map_ = newest->info;
    storage->frozen_ = newest->pieces;
    if (const LiveRecord* live = CarryCandidate(*newest)) {
      try {
        MapUpdate input = ReadCarriedInput(dir, *live);
        std::vector<Eigen::Vector3d> points;
        for (const MapPoint& p : input.points) points.push_back(p.point_in_world);
        storage->carried_seam_ = FrozenTrianglesAmong(dir, *newest, points);
        EC_LOG(kInfo, "state") << "going on from the live surface of run " << live->run
                               << " (snapshot " << live->sequence << ", " << input.points.size()
                               << " points, " << input.cameras.size() << " cameras, "
                               << storage->carried_seam_.size() << " frozen seam triangles)";
        // Only once all of it is read: a run that carries nothing freezes.
        storage->carried_input_ = std::move(input);
        storage->carries_ = CarriedLive{live->run, live->sequence};
      } catch (const InputError& e) {
        EC_LOG(kError, "state") << "the live surface of run " << live->run
                                << " cannot be carried on, it is frozen instead: " << e.what();
        storage->carried_seam_.clear();
      }
    }
  } else {
    storage->map_ = wanted;
    storage->map_.map = state.next_map;
    storage->map_.tile_m = options.tile_m;
    start.push_back(MapRecord(storage->map_));
  }
  start.push_back(
      RunRecord(storage->map_.map, storage->run_, source, storage->resumed_, storage->carries_));
  storage->journal_->Append(start);

  if (storage->resumed_) {
    // Freeze the live surface of earlier runs that this run does not carry
    // on (a crash leaves it only in their last live snapshot). Later
    // freezes see the earlier ones' pieces.
    MapState map = *newest;
    for (std::uint64_t earlier : newest->runs) {
      if (storage->carries_ && storage->carries_->run == earlier) continue;
      storage->FreezeLiveSurface(&map, earlier);
    }
  }
  RemoveAbandonedPieceWrites(dir / "tiles");
  storage->used_bytes_ = DirectoryBytes(dir);
  storage->BudgetReached();  // fills free_bytes_ for the first STATUS
  EC_LOG(kInfo, "state") << (storage->resumed_ ? "resuming map " : "new map ") << storage->map_.map
                         << " as run " << storage->run_ << " in " << dir.string() << ": "
                         << storage->frozen_.size() << " frozen tile pieces, "
                         << storage->FrozenTriangles() << " triangles, "
                         << storage->used_bytes_.load() / kMiB << " MiB"
                         << (state.bad_records > 0 ? " (torn journal tail ignored)" : "");
  return storage;
}

void MapStorage::FreezeLiveSurface(MapState* map, std::uint64_t run) {
  if (map->frozen_runs.count(run) > 0 || map->carried_runs.count(run) > 0 ||
      map->last_live.count(run) == 0) {
    return;
  }
  TriangleMesh surface;
  try {
    surface = UnfrozenLiveSurface(dir_, *map, run);
  } catch (const InputError& e) {
    EC_LOG(kError, "state") << "live snapshot of run " << run
                            << " unreadable, not frozen: " << e.what();
    return;
  }
  const std::uint64_t chunk = first_chunk_++;
  std::vector<FrozenPiece> pieces;
  std::vector<nlohmann::json> records =
      WriteChunkPieces(dir_, map_, run_, run, chunk, surface, &pieces);
  if (records.empty()) {
    records.push_back(
        {{"type", "chunk"}, {"map", map_.map}, {"run", run_}, {"chunk", chunk}, {"pieces", 0}});
  }
  records.back()["freezes"] = {run};
  journal_->Append(records);
  map->frozen_runs.insert(run);
  for (const auto& p : pieces) {
    map->pieces.push_back(p);
    frozen_.push_back(p);
  }
  EC_LOG(kInfo, "state") << "froze the live surface of run " << run << ": "
                         << surface.triangles.size() << " triangles in " << pieces.size()
                         << " tile piece(s)";
}

std::uint64_t MapStorage::FrozenTriangles() const {
  std::uint64_t n = 0;
  for (const auto& p : frozen_) n += p.triangles;
  return n;
}

bool MapStorage::BudgetReached() {
  std::lock_guard<std::mutex> lock(check_mutex_);
  const TimestampNs now = MonotonicNowNs();
  if (now - last_check_ns_ >= kFreeSpaceCheckNs || last_check_ns_ == 0) {
    last_check_ns_ = now;
    struct statvfs fs_stats {};
    if (::statvfs(dir_.c_str(), &fs_stats) == 0) {
      free_bytes_ = static_cast<std::int64_t>(fs_stats.f_bavail) *
                    static_cast<std::int64_t>(fs_stats.f_frsize);
    }
  }
  const bool over_budget =
      options_.disk_budget_mb > 0 && used_bytes_.load() >= options_.disk_budget_mb * kMiB;
  const bool low_space =
      free_bytes_.load() >= 0 && free_bytes_.load() < options_.min_free_mb * kMiB;
  const bool reached = over_budget || low_space;
  if (reached != reached_.load()) {
    reached_ = reached;
    if (reached) {
      EC_LOG(kWarning, "state") << "disk budget reached (" << used_bytes_.load() / kMiB
                                << " MiB used, budget " << options_.disk_budget_mb << " MiB, "
                                << free_bytes_.load() / kMiB << " MiB free, minimum "
                                << options_.min_free_mb
                                << " MiB): new frozen surface is not stored; nothing is deleted";
    } else {
      EC_LOG(kInfo, "state") << "disk budget no longer reached: storing frozen surface again";
    }
  }
  return reached;
}

void MapStorage::CountNotStored(std::uint64_t triangles) {
  chunks_not_stored_.fetch_add(1);
  triangles_not_stored_.fetch_add(triangles);
}

nlohmann::json MapStorage::DiskStatus() const {
  nlohmann::json carries = nullptr;
  if (carries_) carries = {{"run", carries_->run}, {"sequence", carries_->sequence}};
  return {{"map", map_.map},
          {"carries", carries},
          {"run", run_},
          {"resumed", resumed_},
          {"used_bytes", used_bytes_.load()},
          {"budget_bytes", options_.disk_budget_mb * kMiB},
          {"free_bytes", free_bytes_.load()},
          {"min_free_bytes", options_.min_free_mb * kMiB},
          {"budget_reached", reached_.load()},
          {"chunks_not_stored", chunks_not_stored_.load()},
          {"triangles_not_stored", triangles_not_stored_.load()},
          {"journal_bytes", journal_ ? journal_->Bytes() : 0}};
}

std::string MapStorage::DiskStatusLine() const {
  if (!reached_.load()) return {};
  return "disk budget reached, " + std::to_string(chunks_not_stored_.load()) + " chunks not stored";
}

}  // namespace edgecarve
