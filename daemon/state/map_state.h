// The map of a state directory as its journal (journal.h) describes it, and
// the files that hold it: frozen surface in fixed tiles of the local frame,
// live snapshots of each run. docs/DAEMON.md ("State directory") documents
// the layout and the resume rules.
//
// A state directory holds maps; a map has one geodetic origin and frame
// (persisted by its "map" record) and one or more runs (daemon starts).
// Within a map, frozen surface is stored as pieces: the part of one retired
// chunk inside one tile, "tiles/<X>_<Y>/m<map>-r<run>-c<chunk>.ply", a binary
// PLY whose header carries the origin, frame, tile index and tile size. A
// chunk counts only once its "chunk" record follows all its "piece" records.
// A run normally goes on from the previous run's last live snapshot, whose
// back-end input the snapshot keeps ("carries" in its run record); live
// surface of earlier runs that could not be carried on (no input kept) is
// frozen when the run starts, as its first chunk(s).
// Functions here throw InputError (path + reason) on I/O failures.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <unordered_set>
#include <vector>

#include "core/common/geo.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

struct TileKey {
  std::int32_t x = 0;
  std::int32_t y = 0;
  auto operator<=>(const TileKey&) const = default;
};

struct MapInfo {
  std::uint64_t map = 0;  // 0: none
  GeoOrigin origin;
  std::string frame = "enu";
  double tile_m = 100.0;
};

// The tile of a point: floor(a / tile_m), floor(b / tile_m) of the frame's
// horizontal axes (x, y for "enu"; x, z for "kitti_odometry", whose y is
// vertical).
TileKey TileOf(const Eigen::Vector3d& point_in_world, const MapInfo& map);
// The triangles of `mesh` by the tile of their centroid (vertices copied).
std::map<TileKey, TriangleMesh> SplitByTile(const TriangleMesh& mesh, const MapInfo& map);

struct FrozenPiece {
  std::uint64_t run = 0;          // the run that wrote it
  std::uint64_t surface_run = 0;  // the run whose surface it is (differs for chunk 0)
  std::uint64_t chunk = 0;
  TileKey tile;
  std::string file;  // relative to the state directory
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
  std::uint64_t journal_index = 0;  // position of its chunk record in the journal
};

struct LiveRecord {
  std::uint64_t run = 0;
  std::uint64_t sequence = 0;
  std::string file;  // relative to the state directory
  std::uint64_t triangles = 0;
  // The run's chunks numbered below this were retired before the snapshot's
  // view and so are not in it; a chunk at or above it is newer than the
  // snapshot (0: not recorded, then the journal order decides).
  std::uint64_t next_chunk = 0;
  // The back-end input that carves it (core/carving/map_export.h format),
  // relative to the state directory; empty when not kept.
  std::string input;
  std::uint64_t journal_index = 0;  // position of its record in the journal
};

// A run that went on from an earlier run's live snapshot (MapStorage::Open).
struct CarriedLive {
  std::uint64_t run = 0;
  std::uint64_t sequence = 0;
};

struct MapState {
  MapInfo info;
  std::vector<std::uint64_t> runs;                // in start order
  std::vector<FrozenPiece> pieces;                // of complete chunks, in journal order
  std::map<std::uint64_t, LiveRecord> last_live;  // newest live snapshot of each run
  std::set<std::uint64_t> frozen_runs;            // runs whose live surface is in a chunk 0
  std::map<std::uint64_t, CarriedLive> carries;   // run -> the live snapshot it went on from
  // Runs whose last live surface a later run carried on and has since
  // snapshotted: that run's snapshots hold it, so it counts once, there.
  std::set<std::uint64_t> carried_runs;
  std::uint64_t incomplete_pieces = 0;  // pieces without their chunk record
};

struct StateDirectory {
  std::vector<MapState> maps;  // in creation order; back() is the newest
  std::uint64_t next_map = 1;
  std::uint64_t next_run = 1;
  std::uint64_t next_sequence = 1;  // after every snapshot number the journal names
  std::uint64_t bad_records = 0;    // torn tail, ignored
};

StateDirectory LoadStateDirectory(const std::filesystem::path& dir);
// The map with that id, or the newest for 0; nullptr when there is none.
const MapState* FindMap(const StateDirectory& state, std::uint64_t map);

nlohmann::json MapRecord(const MapInfo& map);
nlohmann::json RunRecord(std::uint64_t map, std::uint64_t run, const std::string& source,
                         bool resumed, const std::optional<CarriedLive>& carries = std::nullopt);
nlohmann::json LiveSnapshotRecord(std::uint64_t map, const LiveRecord& live);
// The anchor of a map created without one, once known (the first fix).
nlohmann::json OriginRecord(std::uint64_t map, const GeoOrigin& origin);

// Writes the pieces of one chunk durably (each file fsync'ed, renamed, its
// directory fsync'ed; a new tile directory is fsync'ed into its parent) and
// returns the journal records to append for it (pieces, then the chunk
// record); `pieces` receives what was written. `surface_run` as in
// FrozenPiece. An empty chunk gives no records.
std::vector<nlohmann::json> WriteChunkPieces(const std::filesystem::path& dir, const MapInfo& map,
                                             std::uint64_t run, std::uint64_t surface_run,
                                             std::uint64_t chunk, const TriangleMesh& mesh,
                                             std::vector<FrozenPiece>* pieces);

// `mesh` without the triangles that frozen pieces of the map already hold
// (same three vertex positions at float precision, any rotation); only the
// pieces of tiles that `mesh` touches are read.
TriangleMesh WithoutFrozenTriangles(const std::filesystem::path& dir, const MapState& map,
                                    const TriangleMesh& mesh);

// Keys of the triangles that frozen pieces of `map` hold with all three
// corners among `points` (at stored precision): the seam between frozen
// surface and the live surface a run carries on, which that run's back-end
// could carve and retire a second time. Reads the pieces of the tiles the
// points lie in and of their neighbours.
std::unordered_set<std::string> FrozenTrianglesAmong(const std::filesystem::path& dir,
                                                     const MapState& map,
                                                     const std::vector<Eigen::Vector3d>& points);
// `mesh` without the triangles whose keys are in `keys` (as above).
TriangleMesh WithoutTriangles(const TriangleMesh& mesh,
                              const std::unordered_set<std::string>& keys);

// The live surface of `run` that no later run has frozen or carried on, empty when
// there is none: its last live snapshot minus what frozen pieces hold, and
// minus every triangle that shares a vertex with a chunk the run retired
// after that snapshot. A kill between a chunk and the next snapshot leaves
// the snapshot older than the chunk; where the surface changed in between,
// the newer chunk wins and the snapshot's surface next to it is dropped, so
// the two never share an edge (what is lost was live at the kill).
TriangleMesh UnfrozenLiveSurface(const std::filesystem::path& dir, const MapState& map,
                                 std::uint64_t run);

struct ExportSummary {
  std::uint64_t map = 0;
  std::uint64_t runs = 0;
  std::uint64_t pieces = 0;
  std::uint64_t live_snapshots = 0;  // unfrozen live surfaces included
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
};

// The whole map (every run, or only the surface of `run`) as one binary PLY
// in the map's frame, vertices at the same position welded. Reads the files
// offline; memory grows with the exported map.
ExportSummary ExportMap(const std::filesystem::path& dir, std::uint64_t map,
                        std::optional<std::uint64_t> run, std::ostream& out);

}  // namespace edgecarve
