#include "daemon/map_ply.h"

#include <algorithm>
#include <cstring>
#include <sstream>

#include "core/common/error.h"

namespace edgecarve {
namespace {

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

MapPlyStream::MapPlyStream(std::shared_ptr<const MapView> view, const PlyMetadata& metadata)
    : view_(std::move(view)), header_(Header(metadata, view_->Vertices(), view_->Triangles())) {
  bytes_ = header_.size() + view_->Vertices() * 12 + view_->Triangles() * 13;
}

std::shared_ptr<const TriangleMesh> MapPlyStream::Mesh(std::size_t i) const {
  if (i < view_->retired.size()) return Load(*view_->retired[i]);
  return view_->live;
}

bool MapPlyStream::Next(std::string* out, std::size_t budget) {
  const std::size_t limit = out->size() + std::max<std::size_t>(budget, 16);
  const std::size_t meshes = view_->retired.size() + 1;
  while (out->size() < limit && phase_ < 3) {
    if (phase_ == 0) {
      out->append(header_);
      phase_ = 1;
      continue;
    }
    if (mesh_ >= meshes) {  // end of a pass over the meshes
      ++phase_;
      mesh_ = 0;
      element_ = 0;
      offset_ = 0;
      current_.reset();
      continue;
    }
    if (!current_) current_ = Mesh(mesh_);
    const TriangleMesh& mesh = *current_;
    if (phase_ == 1) {
      char raw[12];
      for (; element_ < mesh.vertices.size() && out->size() < limit; ++element_) {
        const Eigen::Vector3d& v = mesh.vertices[element_];
        const float xyz[3] = {static_cast<float>(v.x()), static_cast<float>(v.y()),
                              static_cast<float>(v.z())};
        std::memcpy(raw, xyz, sizeof raw);
        out->append(raw, sizeof raw);
      }
      if (element_ < mesh.vertices.size()) continue;
    } else {
      char raw[13];
      raw[0] = 3;
      for (; element_ < mesh.triangles.size() && out->size() < limit; ++element_) {
        for (int k = 0; k < 3; ++k) {
          const auto index = static_cast<std::int32_t>(offset_ + mesh.triangles[element_][k]);
          std::memcpy(raw + 1 + 4 * k, &index, 4);
        }
        out->append(raw, sizeof raw);
      }
      if (element_ < mesh.triangles.size()) continue;
      offset_ += mesh.vertices.size();
    }
    ++mesh_;
    element_ = 0;
    current_.reset();
  }
  return phase_ < 3;
}

void WriteMapPly(const MapView& view, const PlyMetadata& metadata, std::ostream& out) {
  // One definition of the bytes: the stream the server sends.
  MapPlyStream stream(std::shared_ptr<const MapView>(&view, [](const MapView*) {}), metadata);
  std::string block;
  bool more = true;
  while (more) {
    block.clear();
    more = stream.Next(&block, 1 << 20);
    out.write(block.data(), static_cast<std::streamsize>(block.size()));
  }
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
