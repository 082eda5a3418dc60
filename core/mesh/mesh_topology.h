// Topology of a triangle mesh, by brute force over its edges and vertex
// fans, independent of how the mesh was produced.
#pragma once

#include <cstdint>
#include <string>

#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

struct TopologyReport {
  std::uint64_t vertices = 0;  // referenced vertices
  std::uint64_t triangles = 0;
  std::uint64_t components = 0;             // connected through shared edges
  std::uint64_t boundary_edges = 0;         // edges in exactly one triangle
  std::uint64_t non_manifold_edges = 0;     // edges in three or more triangles
  std::uint64_t non_manifold_vertices = 0;  // vertex whose triangles form more than one fan
  std::uint64_t inconsistent_edges = 0;     // 2-triangle edges traversed the same direction twice
  std::uint64_t degenerate_triangles = 0;   // repeated vertex index or zero area
  std::uint64_t invalid_indices = 0;        // index >= vertex count
  std::uint64_t unreferenced_vertices = 0;
  std::uint64_t repeated_index_triangles = 0;  // subset of degenerate_triangles
  std::uint64_t edges = 0;                     // distinct undirected edges of valid triangles

  // Every edge in at most two triangles, every vertex a single fan, no bad
  // indices or repeated vertices.
  bool IsManifold() const;
  // IsManifold() and consistently oriented.
  bool IsOrientedManifold() const;
  std::string Summary() const;
};

// Triangles with an invalid or repeated index are counted and then left out
// of the edge, fan and component analysis; zero-area triangles with distinct
// indices stay in it (they are a geometric, not a topological, defect).
TopologyReport AnalyzeTopology(const TriangleMesh& mesh);

}  // namespace edgecarve
