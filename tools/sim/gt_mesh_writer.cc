#include "tools/sim/gt_mesh_writer.h"

#include <cstring>
#include <limits>
#include <vector>

#include "core/common/error.h"

namespace edgecarve::sim {
namespace {

void ReplaceOnce(std::string* text, const std::string& from, const std::string& to) {
  const std::size_t at = text->find(from);
  if (at != std::string::npos) text->replace(at, from.size(), to);
}

template <typename T>
void Put(std::vector<char>* bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes->insert(bytes->end(), raw, raw + sizeof(T));
}

}  // namespace

std::string PlyHeaderFor(const PlyMetadata& metadata, std::uint64_t vertices,
                         std::uint64_t triangles) {
  const std::string empty = EncodePly(TriangleMesh{}, metadata, false);
  std::string header = empty.substr(0, empty.find("end_header\n") + std::strlen("end_header\n"));
  ReplaceOnce(&header, "element vertex 0\n", "element vertex " + std::to_string(vertices) + "\n");
  ReplaceOnce(&header, "element face 0\n", "element face " + std::to_string(triangles) + "\n");
  return header;
}

GtMeshWriter::GtMeshWriter(std::filesystem::path path, PlyMetadata metadata)
    : path_(std::move(path)), metadata_(std::move(metadata)) {
  vertex_path_ = path_;
  vertex_path_ += ".vertices.tmp";
  face_path_ = path_;
  face_path_ += ".faces.tmp";
  vertices_.open(vertex_path_, std::ios::binary | std::ios::trunc);
  faces_.open(face_path_, std::ios::binary | std::ios::trunc);
  if (!vertices_ || !faces_) throw InputError(path_.string(), "cannot create temporary files");
}

GtMeshWriter::~GtMeshWriter() {
  if (finished_) return;
  std::error_code ignored;
  vertices_.close();
  faces_.close();
  std::filesystem::remove(vertex_path_, ignored);
  std::filesystem::remove(face_path_, ignored);
}

void GtMeshWriter::Add(const SceneMesh& mesh) {
  std::vector<char> vbytes, fbytes;
  vbytes.reserve(mesh.vertices.size() * 12);
  fbytes.reserve(mesh.triangles.size() * 13);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    Put(&vbytes, static_cast<float>(v.x()));
    Put(&vbytes, static_cast<float>(v.y()));
    Put(&vbytes, static_cast<float>(v.z()));
  }
  if (vertex_count_ + mesh.vertices.size() >
      static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
    throw InputError(path_.string(), "too many vertices for int PLY face indices");
  }
  for (const SceneTriangle& t : mesh.triangles) {
    Put(&fbytes, static_cast<std::uint8_t>(3));
    for (const std::uint32_t index : t.v) {
      Put(&fbytes, static_cast<std::int32_t>(vertex_count_ + index));
    }
  }
  vertices_.write(vbytes.data(), static_cast<std::streamsize>(vbytes.size()));
  faces_.write(fbytes.data(), static_cast<std::streamsize>(fbytes.size()));
  if (!vertices_ || !faces_) throw InputError(path_.string(), "write failed");
  vertex_count_ += mesh.vertices.size();
  triangle_count_ += mesh.triangles.size();
}

void GtMeshWriter::Finish() {
  vertices_.close();
  faces_.close();
  std::ofstream out(path_, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path_.string(), "cannot create file");
  out << PlyHeaderFor(metadata_, vertex_count_, triangle_count_);
  for (const auto& part : {vertex_path_, face_path_}) {
    std::ifstream in(part, std::ios::binary);
    if (!in) throw InputError(part.string(), "cannot reopen temporary file");
    // Inserting an empty buffer would set failbit on `out`.
    if (std::filesystem::file_size(part) > 0) out << in.rdbuf();
  }
  out.flush();
  if (!out) throw InputError(path_.string(), "write failed");
  out.close();
  std::filesystem::remove(vertex_path_);
  std::filesystem::remove(face_path_);
  finished_ = true;
}

}  // namespace edgecarve::sim
