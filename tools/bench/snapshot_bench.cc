// Cost of a daemon snapshot along a long synthetic drive: the live-part
// snapshot the daemon writes (SnapshotWriter: the live mesh and the back-end
// input that carves it, with the frozen surface stored in tiles by the
// ChunkStore) against a whole-map file written the same way
// (what a snapshot cost before: every chunk rewritten). One line per report
// distance; numbers recorded in docs/RELIABILITY.md.
//
//   edgecarve-snapshot-bench --state-dir DIR [--keyframes 2000] [--points 150]
//       [--rate HZ] [--every-km 1]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/carving/carver.h"
#include "tools/synthetic_drive/synthetic_drive.h"
#include "daemon/chunk_store.h"
#include "daemon/map_ply.h"
#include "daemon/map_storage.h"
#include "daemon/snapshot_writer.h"
#include "daemon/state/atomic_file.h"

namespace {

// The back-end's frozen surface into the daemon's chunk store.
class StoreSink final : public edgecarve::RetiredSurfaceSink {
 public:
  explicit StoreSink(edgecarve::ChunkStore* store) : store_(store) {}
  void Append(const edgecarve::TriangleMesh& chunk) override { store_->Append(chunk); }

 private:
  edgecarve::ChunkStore* store_;
};

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string state_dir;
  int keyframes = 2000, points = 150;
  double rate_hz = 2.0, every_km = 1.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    const std::string value = argv[i + 1];
    if (key == "--state-dir") {
      state_dir = value;
    } else if (key == "--keyframes") {
      keyframes = std::atoi(value.c_str());
    } else if (key == "--points") {
      points = std::atoi(value.c_str());
    } else if (key == "--rate") {
      rate_hz = std::atof(value.c_str());
    } else if (key == "--every-km") {
      every_km = std::atof(value.c_str());
    } else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return 2;
    }
  }
  if (state_dir.empty() || fs::exists(state_dir)) {
    std::fprintf(stderr, "give --state-dir DIR (a new directory)\n");
    return 2;
  }
  try {
    edgecarve::MapOptions map_options;
    map_options.min_free_mb = 0;
    edgecarve::MapInfo wanted;
    wanted.origin = edgecarve::GeoOrigin{48.1, 11.5, 519.0, true};
    auto storage =
        edgecarve::MapStorage::Open(state_dir, map_options, wanted, false, false, "bench");
    edgecarve::ChunkStore chunks(storage.get());
    StoreSink sink(&chunks);
    edgecarve::Carver carver(edgecarve::CarverOptions{}, &sink);
    edgecarve::SyntheticDriveOptions drive_options;
    drive_options.points_per_keyframe = points;
    drive_options.keyframe_rate_hz = rate_hz;
    edgecarve::SyntheticDrive drive(drive_options);
    std::shared_ptr<const edgecarve::MapView> view;
    edgecarve::SnapshotOptions snapshot_options;
    snapshot_options.period_s = 0;
    snapshot_options.keep = 2;
    edgecarve::SnapshotWriter writer(state_dir, snapshot_options, &chunks, [&] { return view; });
    std::printf(
        "# km live_tris map_tris pieces | snapshot_ms snapshot_bytes | whole_map_ms "
        "whole_map_bytes | chunk_write_ms\n");
    double next_km = every_km;
    for (int k = 0; k < keyframes; ++k) {
      carver.Update(drive.Next());
      const auto chunk_start = std::chrono::steady_clock::now();
      chunks.WritePending();  // the snapshot thread does this every 0.5 s
      const double chunk_ms = MsSince(chunk_start);
      if (drive.distance_m() / 1000.0 + 1e-9 < next_km && k + 1 < keyframes) continue;
      next_km += every_km;
      auto live = std::make_shared<edgecarve::TriangleMesh>();
      carver.ExtractLiveMesh(live.get());
      auto v = std::make_shared<edgecarve::MapView>();
      v->live = live;
      v->live_input = std::make_shared<const edgecarve::MapUpdate>(carver.LiveInput());
      v->retired = chunks.Chunks();
      v->origin = wanted.origin;
      v->version = static_cast<std::uint64_t>(k + 1);
      view = v;
      const auto event = writer.WriteNow();
      if (!event) throw std::runtime_error("snapshot failed");
      const auto whole_start = std::chrono::steady_clock::now();
      const fs::path whole = fs::path(state_dir) / "whole-map-comparison.ply";
      edgecarve::WriteFileAtomically(whole, [&](std::ostream& out) {
        edgecarve::WriteMapPly(*v, edgecarve::MapMetadata(*v, 0), out);
      });
      const double whole_ms = MsSince(whole_start);
      const auto whole_bytes = fs::file_size(whole);
      fs::remove(whole);
      std::printf("%.2f %zu %llu %zu | %.2f %llu | %.2f %llu | %.2f\n", drive.distance_m() / 1000.0,
                  live->triangles.size(), static_cast<unsigned long long>(v->Triangles()),
                  v->retired.size(), edgecarve::NanosToMillis(event->duration_ns),
                  static_cast<unsigned long long>(event->bytes), whole_ms,
                  static_cast<unsigned long long>(whole_bytes), chunk_ms);
      std::fflush(stdout);
    }
    const nlohmann::json disk = storage->DiskStatus();
    std::printf("# journal %llu bytes, state directory %lld bytes\n",
                static_cast<unsigned long long>(disk["journal_bytes"].get<std::uint64_t>()),
                static_cast<long long>(disk["used_bytes"].get<std::int64_t>()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
