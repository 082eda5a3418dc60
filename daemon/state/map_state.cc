#include "daemon/state/map_state.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>
#include <unordered_set>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/mesh/ply.h"
#include "daemon/state/atomic_file.h"
#include "daemon/state/journal.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;

std::uint64_t U64(const nlohmann::json& r, const char* key) {
  const auto it = r.find(key);
  return it != r.end() && it->is_number_unsigned() ? it->get<std::uint64_t>() : 0;
}

std::string Str(const nlohmann::json& r, const char* key) {
  const auto it = r.find(key);
  return it != r.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The position of a vertex as stored in every file of the map (binary PLY
// float), as bytes: equal keys are the same stored point.
std::string VertexKey(const Eigen::Vector3d& v) {
  const float xyz[3] = {static_cast<float>(v.x()), static_cast<float>(v.y()),
                        static_cast<float>(v.z())};
  return std::string(reinterpret_cast<const char*>(xyz), sizeof xyz);
}

std::string TriangleKey(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& t) {
  std::array<std::string, 3> k = {VertexKey(mesh.vertices[t[0]]), VertexKey(mesh.vertices[t[1]]),
                                  VertexKey(mesh.vertices[t[2]])};
  std::sort(k.begin(), k.end());
  return k[0] + k[1] + k[2];
}

std::string TileDirName(const TileKey& tile) {
  char name[32];
  std::snprintf(name, sizeof name, "%+05d_%+05d", tile.x, tile.y);
  return name;
}

PlyMetadata PieceMetadata(const MapInfo& map, std::uint64_t run, std::uint64_t surface_run,
                          std::uint64_t chunk, const TileKey& tile) {
  PlyMetadata metadata;
  metadata.origin = map.origin;
  metadata.frame = map.frame;
  metadata.sequence = chunk;
  char text[160];
  std::snprintf(text, sizeof text, "edgecarve tile %d %d %.3f", tile.x, tile.y, map.tile_m);
  metadata.extra_comments.emplace_back(text);
  metadata.extra_comments.push_back(
      "edgecarve map " + std::to_string(map.map) + " run " + std::to_string(run) + " surface_run " +
      std::to_string(surface_run) + " chunk " + std::to_string(chunk));
  return metadata;
}

// Appends the triangles of `part` to `out`, welding vertices by stored position.
class Welder {
 public:
  explicit Welder(TriangleMesh* out) : out_(out) {}
  void Add(const TriangleMesh& part) {
    std::vector<std::uint32_t> remap(part.vertices.size());
    for (std::size_t i = 0; i < part.vertices.size(); ++i) {
      const auto [it, added] = index_.try_emplace(
          VertexKey(part.vertices[i]), static_cast<std::uint32_t>(out_->vertices.size()));
      if (added) out_->vertices.push_back(part.vertices[i]);
      remap[i] = it->second;
    }
    for (const auto& t : part.triangles)
      out_->triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  }

 private:
  TriangleMesh* out_;
  std::unordered_map<std::string, std::uint32_t> index_;
};

// Appends triangle t of `from` to `to`, each vertex copied once (*remap:
// from's vertex index -> to's, -1 while not copied).
void CopyTriangle(const TriangleMesh& from, const std::array<std::uint32_t, 3>& t,
                  std::vector<std::int64_t>* remap, TriangleMesh* to) {
  std::array<std::uint32_t, 3> mapped{};
  for (int k = 0; k < 3; ++k) {
    std::int64_t& index = (*remap)[t[k]];
    if (index < 0) {
      index = static_cast<std::int64_t>(to->vertices.size());
      to->vertices.push_back(from.vertices[t[k]]);
    }
    mapped[k] = static_cast<std::uint32_t>(index);
  }
  to->triangles.push_back(mapped);
}

// The triangles of `mesh` for which keep(triangle) holds, with their vertices.
template <typename Keep>
TriangleMesh KeptTriangles(const TriangleMesh& mesh, Keep keep) {
  TriangleMesh out;
  std::vector<std::int64_t> remap(mesh.vertices.size(), -1);
  for (const auto& t : mesh.triangles) {
    if (keep(t)) CopyTriangle(mesh, t, &remap, &out);
  }
  return out;
}

}  // namespace

TileKey TileOf(const Eigen::Vector3d& p, const MapInfo& map) {
  const double b = map.frame == "kitti_odometry" ? p.z() : p.y();
  auto cell = [&](double v) {
    const double c = std::floor(v / map.tile_m);
    return static_cast<std::int32_t>(std::clamp(c, -2.0e9, 2.0e9));
  };
  return TileKey{cell(p.x()), cell(b)};
}

std::map<TileKey, TriangleMesh> SplitByTile(const TriangleMesh& mesh, const MapInfo& map) {
  std::map<TileKey, TriangleMesh> parts;
  std::map<TileKey, std::vector<std::int64_t>> remaps;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d centroid =
        (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    const TileKey tile = TileOf(centroid, map);
    auto& remap = remaps[tile];
    if (remap.empty()) remap.assign(mesh.vertices.size(), -1);
    CopyTriangle(mesh, t, &remap, &parts[tile]);
  }
  return parts;
}

StateDirectory LoadStateDirectory(const fs::path& dir) {
  StateDirectory state;
  const JournalContents journal = ReadJournal(dir);
  state.bad_records = journal.bad_records;
  std::map<std::pair<std::uint64_t, std::uint64_t>, std::vector<FrozenPiece>> open_chunks;
  std::uint64_t journal_index = 0;
  for (const nlohmann::json& r : journal.records) {
    ++journal_index;
    const std::string type = Str(r, "type");
    const std::uint64_t map_id = U64(r, "map");
    if (type == "map") {
      MapState map;
      map.info.map = map_id;
      const auto origin = r.find("origin");
      if (origin != r.end() && origin->is_array() && origin->size() == 3) {
        map.info.origin = GeoOrigin{(*origin)[0].get<double>(), (*origin)[1].get<double>(),
                                    (*origin)[2].get<double>(), true};
      }
      map.info.frame = Str(r, "frame");
      map.info.tile_m = r.value("tile_m", 100.0);
      state.maps.push_back(std::move(map));
      state.next_map = std::max(state.next_map, map_id + 1);
      open_chunks.clear();
      continue;
    }
    if (state.maps.empty() || state.maps.back().info.map != map_id) continue;  // not ours
    MapState& map = state.maps.back();
    const std::uint64_t run = U64(r, "run");
    if (type == "origin") {
      const auto origin = r.find("origin");
      if (!map.info.origin.valid && origin != r.end() && origin->is_array() &&
          origin->size() == 3) {
        map.info.origin = GeoOrigin{(*origin)[0].get<double>(), (*origin)[1].get<double>(),
                                    (*origin)[2].get<double>(), true};
      }
    } else if (type == "run") {
      map.runs.push_back(run);
      const auto carries = r.find("carries");
      if (carries != r.end() && carries->is_object()) {
        map.carries[run] = CarriedLive{U64(*carries, "run"), U64(*carries, "sequence")};
      }
      state.next_run = std::max(state.next_run, run + 1);
    } else if (type == "piece") {
      FrozenPiece piece;
      piece.run = run;
      piece.surface_run = U64(r, "surface_run");
      piece.chunk = U64(r, "chunk");
      const auto tile = r.find("tile");
      if (tile != r.end() && tile->is_array() && tile->size() == 2) {
        piece.tile = TileKey{(*tile)[0].get<std::int32_t>(), (*tile)[1].get<std::int32_t>()};
      }
      piece.file = Str(r, "file");
      piece.vertices = U64(r, "vertices");
      piece.triangles = U64(r, "triangles");
      open_chunks[{run, piece.chunk}].push_back(piece);
    } else if (type == "chunk") {
      auto it = open_chunks.find({run, U64(r, "chunk")});
      if (it != open_chunks.end() && it->second.size() == U64(r, "pieces")) {
        for (auto& p : it->second) {
          p.journal_index = journal_index;
          map.pieces.push_back(std::move(p));
        }
        open_chunks.erase(it);
      }
      const auto frozen = r.find("freezes");
      if (frozen != r.end() && frozen->is_array()) {
        for (const auto& f : *frozen) map.frozen_runs.insert(f.get<std::uint64_t>());
      }
    } else if (type == "live") {
      LiveRecord live;
      live.run = run;
      live.sequence = U64(r, "sequence");
      live.file = Str(r, "file");
      live.triangles = U64(r, "triangles");
      live.next_chunk = U64(r, "next_chunk");
      live.input = Str(r, "input");
      live.journal_index = journal_index;
      map.last_live[run] = live;
      state.next_sequence = std::max(state.next_sequence, live.sequence + 1);
    }
  }
  for (const auto& [key, pieces] : open_chunks) {
    if (!state.maps.empty()) state.maps.back().incomplete_pieces += pieces.size();
  }
  for (MapState& map : state.maps) {
    for (const auto& [run, from] : map.carries) {
      const auto own = map.last_live.find(run);
      const auto earlier = map.last_live.find(from.run);
      if (own != map.last_live.end() && earlier != map.last_live.end() &&
          earlier->second.sequence == from.sequence &&
          own->second.journal_index > earlier->second.journal_index) {
        map.carried_runs.insert(from.run);
      }
    }
  }
  return state;
}

const MapState* FindMap(const StateDirectory& state, std::uint64_t map) {
  if (state.maps.empty()) return nullptr;
  if (map == 0) return &state.maps.back();
  for (const auto& m : state.maps) {
    if (m.info.map == map) return &m;
  }
  return nullptr;
}

nlohmann::json MapRecord(const MapInfo& map) {
  nlohmann::json r = {
      {"type", "map"}, {"map", map.map}, {"frame", map.frame}, {"tile_m", map.tile_m}};
  if (map.origin.valid) {
    r["origin"] = {map.origin.latitude_deg, map.origin.longitude_deg, map.origin.altitude_m};
  } else {
    r["origin"] = nullptr;
  }
  return r;
}

nlohmann::json RunRecord(std::uint64_t map, std::uint64_t run, const std::string& source,
                         bool resumed, const std::optional<CarriedLive>& carries) {
  nlohmann::json r = {{"type", "run"},    {"map", map},         {"run", run},
                      {"source", source}, {"resumed", resumed}, {"realtime_ns", RealtimeNowNs()}};
  if (carries) r["carries"] = {{"run", carries->run}, {"sequence", carries->sequence}};
  return r;
}

nlohmann::json OriginRecord(std::uint64_t map, const GeoOrigin& origin) {
  return {{"type", "origin"},
          {"map", map},
          {"origin", {origin.latitude_deg, origin.longitude_deg, origin.altitude_m}}};
}

nlohmann::json LiveSnapshotRecord(std::uint64_t map, const LiveRecord& live) {
  nlohmann::json r = {{"type", "live"},
                      {"map", map},
                      {"run", live.run},
                      {"sequence", live.sequence},
                      {"file", live.file},
                      {"triangles", live.triangles},
                      {"next_chunk", live.next_chunk}};
  if (!live.input.empty()) r["input"] = live.input;
  return r;
}

std::vector<nlohmann::json> WriteChunkPieces(const fs::path& dir, const MapInfo& map,
                                             std::uint64_t run, std::uint64_t surface_run,
                                             std::uint64_t chunk, const TriangleMesh& mesh,
                                             std::vector<FrozenPiece>* pieces) {
  std::vector<nlohmann::json> records;
  if (mesh.triangles.empty()) return records;
  const fs::path tiles = dir / "tiles";
  std::error_code error;
  if (!fs::exists(tiles, error)) {
    fs::create_directories(tiles, error);
    if (error) throw InputError(tiles.string(), "cannot create: " + error.message());
    SyncDirectory(dir);
  }
  for (const auto& [tile, part] : SplitByTile(mesh, map)) {
    const fs::path tile_dir = tiles / TileDirName(tile);
    if (!fs::exists(tile_dir, error)) {
      fs::create_directories(tile_dir, error);
      if (error) throw InputError(tile_dir.string(), "cannot create: " + error.message());
      SyncDirectory(tiles);  // the new tile directory survives a power cut
    }
    char name[80];
    std::snprintf(name, sizeof name, "m%06llu-r%06llu-c%06llu.ply",
                  static_cast<unsigned long long>(map.map), static_cast<unsigned long long>(run),
                  static_cast<unsigned long long>(chunk));
    const PlyMetadata metadata = PieceMetadata(map, run, surface_run, chunk, tile);
    WriteFileAtomically(tile_dir / name, [&](std::ostream& out) { WritePly(part, metadata, out); });
    FrozenPiece piece;
    piece.run = run;
    piece.surface_run = surface_run;
    piece.chunk = chunk;
    piece.tile = tile;
    piece.file = (fs::path("tiles") / TileDirName(tile) / name).string();
    piece.vertices = part.vertices.size();
    piece.triangles = part.triangles.size();
    records.push_back({{"type", "piece"},
                       {"map", map.map},
                       {"run", run},
                       {"surface_run", surface_run},
                       {"chunk", chunk},
                       {"tile", {tile.x, tile.y}},
                       {"file", piece.file},
                       {"vertices", piece.vertices},
                       {"triangles", piece.triangles}});
    pieces->push_back(std::move(piece));
  }
  records.push_back({{"type", "chunk"},
                     {"map", map.map},
                     {"run", run},
                     {"chunk", chunk},
                     {"pieces", records.size()}});
  return records;
}

TriangleMesh WithoutFrozenTriangles(const fs::path& dir, const MapState& map,
                                    const TriangleMesh& mesh) {
  std::set<TileKey> touched;
  for (const auto& [tile, part] : SplitByTile(mesh, map.info)) touched.insert(tile);
  std::unordered_set<std::string> frozen;
  for (const FrozenPiece& piece : map.pieces) {
    if (touched.count(piece.tile) == 0) continue;
    const TriangleMesh part = ReadPlyFile(dir / piece.file);
    for (const auto& t : part.triangles) frozen.insert(TriangleKey(part, t));
  }
  return KeptTriangles(mesh, [&](const std::array<std::uint32_t, 3>& t) {
    return frozen.count(TriangleKey(mesh, t)) == 0;
  });
}

namespace {

// Whether `piece` is surface that `run` retired after its snapshot `live`.
bool RetiredAfter(const FrozenPiece& piece, std::uint64_t run, const LiveRecord& live) {
  if (piece.run != run || piece.surface_run != run) return false;
  return live.next_chunk > 0 ? piece.chunk >= live.next_chunk
                             : piece.journal_index > live.journal_index;
}

}  // namespace

std::unordered_set<std::string> FrozenTrianglesAmong(const fs::path& dir, const MapState& map,
                                                     const std::vector<Eigen::Vector3d>& points) {
  std::unordered_set<std::string> corners;
  std::set<TileKey> tiles;
  for (const auto& p : points) {
    corners.insert(VertexKey(p));
    const TileKey t = TileOf(p, map.info);
    // A triangle's tile is its centroid's, which may be a neighbour's.
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) tiles.insert(TileKey{t.x + dx, t.y + dy});
    }
  }
  std::unordered_set<std::string> seam;
  for (const FrozenPiece& piece : map.pieces) {
    if (tiles.count(piece.tile) == 0) continue;
    const TriangleMesh part = ReadPlyFile(dir / piece.file);
    for (const auto& t : part.triangles) {
      if (corners.count(VertexKey(part.vertices[t[0]])) > 0 &&
          corners.count(VertexKey(part.vertices[t[1]])) > 0 &&
          corners.count(VertexKey(part.vertices[t[2]])) > 0) {
        seam.insert(TriangleKey(part, t));
      }
    }
  }
  return seam;
}

TriangleMesh WithoutTriangles(const TriangleMesh& mesh,
                              const std::unordered_set<std::string>& keys) {
  if (keys.empty()) return mesh;
  return KeptTriangles(mesh, [&](const std::array<std::uint32_t, 3>& t) {
    return keys.count(TriangleKey(mesh, t)) == 0;
  });
}

TriangleMesh UnfrozenLiveSurface(const fs::path& dir, const MapState& map, std::uint64_t run) {
  const auto live = map.last_live.find(run);
  if (live == map.last_live.end() || map.frozen_runs.count(run) > 0 ||
      map.carried_runs.count(run) > 0) {
    return {};
  }
  std::unordered_set<std::string> newer;
  for (const FrozenPiece& piece : map.pieces) {
    if (!RetiredAfter(piece, run, live->second)) continue;
    const TriangleMesh part = ReadPlyFile(dir / piece.file);
    for (const auto& v : part.vertices) newer.insert(VertexKey(v));
  }
  const TriangleMesh snapshot = ReadPlyFile(dir / live->second.file);
  auto older = [&](const Eigen::Vector3d& v) { return newer.count(VertexKey(v)) == 0; };
  return WithoutFrozenTriangles(
      dir, map, KeptTriangles(snapshot, [&](const std::array<std::uint32_t, 3>& t) {
        return older(snapshot.vertices[t[0]]) && older(snapshot.vertices[t[1]]) &&
               older(snapshot.vertices[t[2]]);
      }));
}

ExportSummary ExportMap(const fs::path& dir, std::uint64_t map_id, std::optional<std::uint64_t> run,
                        std::ostream& out) {
  const StateDirectory state = LoadStateDirectory(dir);
  const MapState* map = FindMap(state, map_id);
  if (map == nullptr) {
    throw InputError((dir / "journal").string(), map_id == 0 ? "no map in this state directory"
                                                             : "no map " + std::to_string(map_id));
  }
  ExportSummary summary;
  summary.map = map->info.map;
  summary.runs = map->runs.size();
  TriangleMesh mesh;
  Welder welder(&mesh);
  for (const FrozenPiece& piece : map->pieces) {
    if (run && piece.surface_run != *run) continue;
    welder.Add(ReadPlyFile(dir / piece.file));
    ++summary.pieces;
  }
  for (std::uint64_t r : map->runs) {
    if (run && r != *run) continue;
    const TriangleMesh live = UnfrozenLiveSurface(dir, *map, r);
    if (live.triangles.empty()) continue;
    welder.Add(live);
    ++summary.live_snapshots;
  }
  PlyMetadata metadata;
  metadata.origin = map->info.origin;
  metadata.frame = map->info.frame;
  metadata.extra_comments.push_back("edgecarve export map " + std::to_string(map->info.map) +
                                    " runs " + std::to_string(map->runs.size()) +
                                    (run ? " surface_run " + std::to_string(*run) : ""));
  WritePly(mesh, metadata, out);
  summary.vertices = mesh.vertices.size();
  summary.triangles = mesh.triangles.size();
  return summary;
}

}  // namespace edgecarve
