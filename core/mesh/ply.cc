#include "core/mesh/ply.h"

#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "core/common/error.h"
#include "core/mesh/ply_internal.h"

namespace edgecarve {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY writer emits the host's bytes as binary_little_endian");

constexpr const char* kOutputWhere = "PLY output stream";

bool IsSingleToken(const std::string& text) {
  if (text.empty()) return false;
  for (const char c : text) {
    // Unsigned: bytes of UTF-8 names are tokens like ASCII letters.
    if (static_cast<unsigned char>(c) <= ' ' || c == 127) return false;
  }
  return true;
}

template <typename T>
void Append(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

void AppendPoint(std::string& bytes, const Eigen::Vector3d& p) {
  Append(bytes, static_cast<float>(p.x()));
  Append(bytes, static_cast<float>(p.y()));
  Append(bytes, static_cast<float>(p.z()));
}

void WriteAll(std::ostream& out, const std::string& header, const std::string& body) {
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(body.data(), static_cast<std::streamsize>(body.size()));
  out.flush();
  if (!out) throw InputError(kOutputWhere, "write failed");
}

}  // namespace

namespace ply_internal {

std::string ExactDouble(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string MetadataHeader(const PlyMetadata& metadata) {
  if (!IsSingleToken(metadata.frame)) {
    throw std::invalid_argument("PLY metadata frame must be a single token, got '" +
                                metadata.frame + "'");
  }
  std::string header;
  if (metadata.origin.valid) {
    header += std::string("comment ") + kCommentPrefix + "origin " +
              ExactDouble(metadata.origin.latitude_deg) + " " +
              ExactDouble(metadata.origin.longitude_deg) + " " +
              ExactDouble(metadata.origin.altitude_m) + "\n";
  }
  header += std::string("comment ") + kCommentPrefix + "frame " + metadata.frame + "\n";
  header += std::string("comment ") + kCommentPrefix + "time_ns " +
            std::to_string(metadata.time_ns) + "\n";
  header += std::string("comment ") + kCommentPrefix + "sequence " +
            std::to_string(metadata.sequence) + "\n";
  for (std::string comment : metadata.extra_comments) {
    // A line break inside a comment would end the header line early.
    for (char& c : comment) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    header += "comment " + comment + "\n";
  }
  return header;
}

}  // namespace ply_internal

void WritePly(const TriangleMesh& mesh, const PlyMetadata& metadata, std::ostream& out,
              bool points_only) {
  const std::size_t vertex_count = mesh.vertices.size();
  if (!points_only && vertex_count > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument("mesh has too many vertices for int PLY face indices");
  }
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  header += ply_internal::MetadataHeader(metadata);
  header += "element vertex " + std::to_string(vertex_count) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (!points_only) {
    header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
    header += "property list uchar int vertex_indices\n";
  }
  header += "end_header\n";

  std::string body;
  body.reserve(vertex_count * 12 + (points_only ? 0 : mesh.triangles.size() * 13));
  for (const Eigen::Vector3d& v : mesh.vertices) AppendPoint(body, v);
  if (!points_only) {
    for (const auto& triangle : mesh.triangles) {
      Append(body, static_cast<std::uint8_t>(3));
      for (const std::uint32_t index : triangle) {
        if (index >= vertex_count) {
          throw std::invalid_argument("triangle index " + std::to_string(index) +
                                      " out of range for " + std::to_string(vertex_count) +
                                      " vertices");
        }
        Append(body, static_cast<std::int32_t>(index));
      }
    }
  }
  WriteAll(out, header, body);
}

std::string EncodePly(const TriangleMesh& mesh, const PlyMetadata& metadata, bool points_only) {
  std::ostringstream out(std::ios::binary);
  WritePly(mesh, metadata, out, points_only);
  return std::move(out).str();
}

const std::vector<float>* PlyPointCloud::Scalar(const std::string& name) const {
  for (const auto& [scalar_name, values] : scalars) {
    if (scalar_name == name) return &values;
  }
  return nullptr;
}

void WritePlyPointCloud(const PlyPointCloud& cloud, const PlyMetadata& metadata,
                        std::ostream& out) {
  const std::size_t count = cloud.points.size();
  const bool has_colors = !cloud.colors.empty();
  if (has_colors && cloud.colors.size() != count) {
    throw std::invalid_argument("point cloud has " + std::to_string(cloud.colors.size()) +
                                " colours for " + std::to_string(count) + " points");
  }
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  header += ply_internal::MetadataHeader(metadata);
  header += "element vertex " + std::to_string(count) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  for (const auto& [name, values] : cloud.scalars) {
    if (!IsSingleToken(name)) {
      throw std::invalid_argument("PLY property name must be a single token, got '" + name + "'");
    }
    if (values.size() != count) {
      throw std::invalid_argument("scalar '" + name + "' has " + std::to_string(values.size()) +
                                  " values for " + std::to_string(count) + " points");
    }
    header += "property float " + name + "\n";
  }
  if (has_colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "end_header\n";

  std::string body;
  body.reserve(count * (12 + 4 * cloud.scalars.size() + (has_colors ? 3 : 0)));
  for (std::size_t i = 0; i < count; ++i) {
    AppendPoint(body, cloud.points[i]);
    for (const auto& scalar : cloud.scalars) Append(body, scalar.second[i]);
    if (has_colors) body.append(reinterpret_cast<const char*>(cloud.colors[i].data()), 3);
  }
  WriteAll(out, header, body);
}

std::string EncodePlyPointCloud(const PlyPointCloud& cloud, const PlyMetadata& metadata) {
  std::ostringstream out(std::ios::binary);
  WritePlyPointCloud(cloud, metadata, out);
  return std::move(out).str();
}

}  // namespace edgecarve
