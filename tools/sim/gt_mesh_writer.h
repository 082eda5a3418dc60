// Streams the static scene into gt_mesh.ply without holding it in memory.
//
// Vertices and faces go to two temporary files beside the target as tiles
// are generated; Finish() writes the header (core/mesh's WritePly header for
// the final counts) and concatenates them. The result is byte-identical to
// WritePly of the whole mesh (tested), so every PLY reader of the project
// reads it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "core/mesh/ply.h"
#include "tools/sim/scene.h"

namespace edgecarve::sim {

class GtMeshWriter {
 public:
  // Throws InputError when the files cannot be created.
  GtMeshWriter(std::filesystem::path path, PlyMetadata metadata);
  ~GtMeshWriter();
  GtMeshWriter(const GtMeshWriter&) = delete;
  GtMeshWriter& operator=(const GtMeshWriter&) = delete;

  void Add(const SceneMesh& mesh);
  void Finish();  // throws InputError on write failure
  std::uint64_t NumVertices() const { return vertex_count_; }
  std::uint64_t NumTriangles() const { return triangle_count_; }

 private:
  std::filesystem::path path_, vertex_path_, face_path_;
  PlyMetadata metadata_;
  std::ofstream vertices_, faces_;
  std::uint64_t vertex_count_ = 0, triangle_count_ = 0;
  bool finished_ = false;
};

// The header WritePly emits for a mesh with these counts.
std::string PlyHeaderFor(const PlyMetadata& metadata, std::uint64_t vertices,
                         std::uint64_t triangles);

}  // namespace edgecarve::sim
