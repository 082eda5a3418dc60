// A small writer of the state directory for the power-cut test: one run of
// the daemon's own write path (MapStorage, ChunkStore, SnapshotWriter) that
// resumes the directory's map (going on from its newest live snapshot),
// stores chunks in several tiles and writes live snapshots with their
// back-end input, and prints "durable chunk RUN CHUNK" / "durable live RUN
// SEQUENCE" as soon as each call that made it durable has returned.
//   edgecarve-test-state-writer STATE_DIR
#include <cstdio>
#include <memory>
#include <optional>

#include "core/common/error.h"
#include "daemon/chunk_store.h"
#include "daemon/map_storage.h"
#include "daemon/snapshot_writer.h"

namespace {

edgecarve::TriangleMesh Tetrahedron(const Eigen::Vector3d& at) {
  edgecarve::TriangleMesh mesh;
  mesh.vertices = {at, at + Eigen::Vector3d(1, 0, 0), at + Eigen::Vector3d(0, 1, 0),
                   at + Eigen::Vector3d(0, 0, 1)};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace edgecarve;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s STATE_DIR\n", argv[0]);
    return 2;
  }
  try {
    MapOptions options;
    options.min_free_mb = 0;
    MapInfo wanted;
    wanted.origin = GeoOrigin{48.1, 11.5, 519.0, true};
    auto storage = MapStorage::Open(argv[1], options, wanted, /*resume=*/true,
                                    /*adopt_origin=*/false, "powercut");
    const std::uint64_t run = storage->Run();
    if (storage->Carries()) {
      const std::optional<MapUpdate> input = storage->TakeCarriedInput();
      if (!input || input->points.empty()) throw InputError(argv[1], "carried-on input empty");
    }
    ChunkStore chunks(storage.get());
    std::shared_ptr<const MapView> view;
    SnapshotOptions snapshot_options;
    snapshot_options.period_s = 0;
    snapshot_options.keep = 1;
    SnapshotWriter writer(argv[1], snapshot_options, &chunks, [&] { return view; });
    double x = 1000.0 * static_cast<double>(run);  // each run's surface in its own tiles
    for (int step = 0; step < 2; ++step) {
      const std::uint64_t first = chunks.ChunksWritten();
      TriangleMesh chunk = Tetrahedron({x, 0, 0});
      const TriangleMesh other = Tetrahedron({x + 150.0, 0, 0});  // another tile
      for (const auto& v : other.vertices) chunk.vertices.push_back(v);
      for (const auto& t : other.triangles)
        chunk.triangles.push_back({t[0] + 4, t[1] + 4, t[2] + 4});
      chunks.Append(chunk);
      if (chunks.WritePending() != 1) throw InputError(argv[1], "chunk not written");
      std::printf("durable chunk %llu %llu\n", static_cast<unsigned long long>(run),
                  static_cast<unsigned long long>(storage->FirstChunk() + first));
      std::fflush(stdout);
      auto live = std::make_shared<MapView>();
      live->live = std::make_shared<const TriangleMesh>(Tetrahedron({x + 50.0, 0, 0}));
      live->origin = wanted.origin;
      live->version = static_cast<std::uint64_t>(step + 1);
      auto input = std::make_shared<MapUpdate>();  // what carves it, for a restart
      input->cameras.emplace_back();
      for (const auto& v : live->live->vertices) {
        MapPoint p;
        p.id = input->points.size();
        p.point_in_world = v;
        p.seen_by = {0};
        input->points.push_back(p);
      }
      live->live_input = input;
      view = live;
      const auto event = writer.WriteNow();
      if (!event) throw InputError(argv[1], "snapshot not written");
      std::printf("durable live %llu %llu\n", static_cast<unsigned long long>(run),
                  static_cast<unsigned long long>(event->sequence));
      std::fflush(stdout);
      x += 300.0;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "state writer: %s\n", e.what());
    return 1;
  }
}
