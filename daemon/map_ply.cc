#include "daemon/map_ply.h"

#include <algorithm>
#include <cstring>
#include <sstream>

#include "core/common/error.h"

namespace edgecarve {
namespace {

template <typename T>
void Put(std::ostream& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out.write(raw, sizeof(T));
}

std::string Header(const PlyMetadata& metadata, std::uint64_t vertices, std::uint64_t triangles) {
  // The same header EncodePly writes, built from an empty mesh so that the
  // comment format has a single definition (core/mesh/ply.cc).
  std::string empty = EncodePly(TriangleMesh{}, metadata);
  const std::size_t cut = empty.find("element vertex");
  std::string header = empty.substr(0, cut);
  header += "element vertex " + std::to_string(vertices) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  header += "element face " + std::to_string(triangles) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  return header;
}

// The chunk's mesh, from memory or read back from its file.
std::shared_ptr<const TriangleMesh> Load(const RetiredChunk& chunk) {
  if (chunk.mesh) return chunk.mesh;
  return std::make_shared<const TriangleMesh>(ReadPlyFile(chunk.path));
}

std::uint64_t HeaderBytes(const PlyMetadata& metadata) {
  return Header(metadata, 0, 0).size() + 40;  // + room for the digits of the counts
}

// False when no triangle of a tiled piece can have its centroid within the
// crop: the horizontal distance from the centre to the tile's square
// exceeds the radius.
bool TileMayIntersect(const RetiredChunk& chunk, const MapCrop& crop) {
  if (!chunk.has_tile || chunk.tile_m <= 0.0) return true;
  const double a = crop.center.x();
  const double b = chunk.tile_xz ? crop.center.z() : crop.center.y();
  const double a0 = chunk.tile_x * chunk.tile_m, b0 = chunk.tile_y * chunk.tile_m;
  const double da = std::max({a0 - a, 0.0, a - (a0 + chunk.tile_m)});
  const double db = std::max({b0 - b, 0.0, b - (b0 + chunk.tile_m)});
  return da * da + db * db <= crop.radius_m * crop.radius_m;
}

void AppendCropped(const TriangleMesh& mesh, const MapCrop& crop, TriangleMesh* out) {
  std::vector<std::int64_t> remap(mesh.vertices.size(), -1);
  const double r2 = crop.radius_m * crop.radius_m;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d centroid =
        (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    if ((centroid - crop.center).squaredNorm() > r2) continue;
    std::array<std::uint32_t, 3> mapped{};
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = static_cast<std::int64_t>(out->vertices.size());
        out->vertices.push_back(mesh.vertices[t[k]]);
      }
      mapped[k] = static_cast<std::uint32_t>(remap[t[k]]);
    }
    out->triangles.push_back(mapped);
  }
}

}  // namespace

std::uint64_t MapView::Vertices() const {
  std::uint64_t n = live ? live->vertices.size() : 0;
  for (const auto& c : retired) n += c->vertices;
  return n;
}

std::uint64_t MapView::Triangles() const {
  std::uint64_t n = live ? live->triangles.size() : 0;
  for (const auto& c : retired) n += c->triangles;
  return n;
}

PlyMetadata MapMetadata(const MapView& view, std::uint64_t sequence) {
  PlyMetadata metadata;
  metadata.origin = view.origin;
  metadata.frame = view.frame;
  metadata.time_ns = view.time_ns;
  metadata.sequence = sequence;
  metadata.extra_comments.push_back("edgecarve frames " + std::to_string(view.frames));
  metadata.extra_comments.push_back("edgecarve retired_chunks " +
                                    std::to_string(view.retired.size()));
  return metadata;
}

void WriteMapPly(const MapView& view, const PlyMetadata& metadata, std::ostream& out) {
  const std::string header = Header(metadata, view.Vertices(), view.Triangles());
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  auto write_vertices = [&](const TriangleMesh& mesh) {
    for (const auto& v : mesh.vertices) {
      Put(out, static_cast<float>(v.x()));
      Put(out, static_cast<float>(v.y()));
      Put(out, static_cast<float>(v.z()));
    }
  };
  for (const auto& chunk : view.retired) write_vertices(*Load(*chunk));
  write_vertices(*view.live);
  std::uint64_t offset = 0;
  auto write_faces = [&](const TriangleMesh& mesh) {
    for (const auto& t : mesh.triangles) {
      Put(out, static_cast<std::uint8_t>(3));
      for (std::uint32_t i : t) Put(out, static_cast<std::int32_t>(offset + i));
    }
    offset += mesh.vertices.size();
  };
  for (const auto& chunk : view.retired) write_faces(*Load(*chunk));
  write_faces(*view.live);
  out.flush();
  if (!out) throw InputError("map PLY", "output stream failed");
}

std::optional<std::string> EncodeMapPly(const MapView& view, const PlyMetadata& metadata,
                                        const std::optional<MapCrop>& crop,
                                        std::int64_t max_bytes) {
  if (crop) {
    TriangleMesh part;
    for (const auto& chunk : view.retired) {
      if (!TileMayIntersect(*chunk, *crop)) continue;  // not read at all
      AppendCropped(*Load(*chunk), *crop, &part);
    }
    AppendCropped(*view.live, *crop, &part);
    const std::uint64_t bytes =
        HeaderBytes(metadata) + part.vertices.size() * 12 + part.triangles.size() * 13;
    if (bytes > static_cast<std::uint64_t>(max_bytes)) return std::nullopt;
    return EncodePly(part, metadata);
  }
  const std::uint64_t bytes = HeaderBytes(metadata) + view.Vertices() * 12 + view.Triangles() * 13;
  if (bytes > static_cast<std::uint64_t>(max_bytes)) return std::nullopt;
  std::ostringstream out;
  WriteMapPly(view, metadata, out);
  return std::move(out).str();
}

}  // namespace edgecarve
