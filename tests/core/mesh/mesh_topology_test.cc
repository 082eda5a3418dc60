#include "core/mesh/mesh_topology.h"

#include <gtest/gtest.h>

#include "tests/common/test_meshes.h"

namespace edgecarve {
namespace {

using testing::Tetrahedron;

void Append(TriangleMesh& mesh, const TriangleMesh& other) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), other.vertices.begin(), other.vertices.end());
  for (auto t : other.triangles) mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

TEST(MeshTopology, TetrahedronIsAClosedOrientedManifold) {
  const TopologyReport r = AnalyzeTopology(Tetrahedron());
  EXPECT_EQ(r.vertices, 4U);
  EXPECT_EQ(r.triangles, 4U);
  EXPECT_EQ(r.edges, 6U);
  EXPECT_EQ(r.components, 1U);
  EXPECT_EQ(r.boundary_edges, 0U);
  EXPECT_EQ(r.non_manifold_edges, 0U);
  EXPECT_EQ(r.non_manifold_vertices, 0U);
  EXPECT_EQ(r.inconsistent_edges, 0U);
  EXPECT_EQ(r.degenerate_triangles, 0U);
  EXPECT_TRUE(r.IsOrientedManifold());
  EXPECT_NE(r.Summary().find("oriented manifold"), std::string::npos);
}

TEST(MeshTopology, TwoTetrahedraSharingAVertexPinchIt) {
  TriangleMesh mesh = Tetrahedron();
  TriangleMesh second = Tetrahedron(Eigen::Vector3d(1, 0, 0));
  Append(mesh, second);
  // Weld the second tetrahedron's origin onto the first one's vertex 1.
  for (auto& t : mesh.triangles) {
    for (auto& v : t) {
      if (v == 4) v = 1;
    }
  }
  const TopologyReport r = AnalyzeTopology(mesh);
  EXPECT_EQ(r.non_manifold_vertices, 1U);
  EXPECT_EQ(r.non_manifold_edges, 0U);
  EXPECT_EQ(r.boundary_edges, 0U);
  EXPECT_EQ(r.components, 2U);  // vertex contact does not join components
  EXPECT_EQ(r.unreferenced_vertices, 1U);
  EXPECT_EQ(r.vertices, 7U);
  EXPECT_FALSE(r.IsManifold());
}

TEST(MeshTopology, ThreeTrianglesOnOneEdge) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  mesh.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const TopologyReport r = AnalyzeTopology(mesh);
  EXPECT_EQ(r.non_manifold_edges, 1U);
  EXPECT_EQ(r.boundary_edges, 6U);
  EXPECT_EQ(r.components, 1U);
  EXPECT_FALSE(r.IsManifold());
}

TEST(MeshTopology, FlippedTriangleIsInconsistent) {
  TriangleMesh mesh = Tetrahedron();
  std::swap(mesh.triangles[3][1], mesh.triangles[3][2]);
  const TopologyReport r = AnalyzeTopology(mesh);
  EXPECT_EQ(r.inconsistent_edges, 3U);
  EXPECT_TRUE(r.IsManifold());
  EXPECT_FALSE(r.IsOrientedManifold());
}

TEST(MeshTopology, OpenStripHasBoundaryEdges) {
  // Four triangles over a 5 x 2 grid of vertices: a strip with one boundary loop.
  TriangleMesh mesh;
  for (int i = 0; i < 3; ++i) {
    mesh.vertices.emplace_back(i, 0, 0);
    mesh.vertices.emplace_back(i, 1, 0);
  }
  mesh.triangles = {{0, 2, 1}, {1, 2, 3}, {2, 4, 3}, {3, 4, 5}};
  const TopologyReport r = AnalyzeTopology(mesh);
  EXPECT_EQ(r.boundary_edges, 6U);
  EXPECT_EQ(r.edges, 9U);
  EXPECT_EQ(r.non_manifold_vertices, 0U);
  EXPECT_EQ(r.inconsistent_edges, 0U);
  EXPECT_EQ(r.components, 1U);
  EXPECT_TRUE(r.IsOrientedManifold());
}

TEST(MeshTopology, TwoFansAtABoundaryVertex) {
  // Two triangles touching only at vertex 0 (a bow tie).
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 3, 4}};
  const TopologyReport r = AnalyzeTopology(mesh);
  EXPECT_EQ(r.non_manifold_vertices, 1U);
  EXPECT_EQ(r.components, 2U);
}

TEST(MeshTopology, DegenerateInvalidAndUnreferenced) {
  TriangleMesh mesh = Tetrahedron();
  mesh.vertices.emplace_back(2, 0, 0);   // collinear with 0 and 1
  mesh.vertices.emplace_back(9, 9, 9);   // never used
  mesh.triangles.push_back({0, 1, 4});   // zero area, distinct indices
  mesh.triangles.push_back({2, 2, 3});   // repeated index
  mesh.triangles.push_back({0, 1, 17});  // invalid index
  const TopologyReport r = AnalyzeTopology(mesh);
  EXPECT_EQ(r.degenerate_triangles, 2U);
  EXPECT_EQ(r.repeated_index_triangles, 1U);
  EXPECT_EQ(r.invalid_indices, 1U);
  EXPECT_EQ(r.unreferenced_vertices, 1U);
  EXPECT_EQ(r.non_manifold_edges, 1U);  // edge 0-1 now in three triangles
  EXPECT_FALSE(r.IsManifold());
}

TEST(MeshTopology, EmptyMesh) {
  const TopologyReport r = AnalyzeTopology(TriangleMesh{});
  EXPECT_EQ(r.components, 0U);
  EXPECT_EQ(r.triangles, 0U);
  EXPECT_TRUE(r.IsOrientedManifold());
}

}  // namespace
}  // namespace edgecarve
