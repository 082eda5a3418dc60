// Helpers shared by the edgecarved end-to-end tests in this folder: running
// edgecarvectl against the daemon's socket, reading a file whole and checking
// a PLY from the daemon. Header-only (GoogleTest assertions inside).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "tests/common/test_support.h"

namespace edgecarve::testing {

// `edgecarvectl --socket SOCKET ARGS` (ARGS: shell words, may redirect); its
// exit status, the output in *output.
inline int RunCtl(const std::string& socket, const std::string& args, std::string* output) {
  return RunCommand(
      "'" + BuiltProgram("edgecarvectl").string() + "' --socket '" + socket + "' " + args, output);
}

// The whole file (empty when it cannot be read).
inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Parses a PLY and checks its topology. `strict`: a 2-manifold (every edge
// in at most two triangles, every vertex one fan). Mid-run live meshes are
// checked for edges and orientation only, and a pinched vertex is recorded:
// the live surface comes straight from Carver::ExtractLiveMesh
// (core/carving), whose own tests own the vertex-fan invariant. `source`
// names the bytes in parse errors.
inline TriangleMesh ParseManifold(const std::string& bytes, std::uint64_t* sequence = nullptr,
                                  bool strict = true, const std::string& source = "reply") {
  std::istringstream in(bytes);
  PlyMetadata metadata;
  TriangleMesh mesh = ReadPly(in, source, &metadata);
  const TopologyReport topology = AnalyzeTopology(mesh);
  if (strict) {
    EXPECT_TRUE(topology.IsManifold()) << topology.Summary();
  } else {
    EXPECT_EQ(topology.non_manifold_edges, 0U) << topology.Summary();
    EXPECT_EQ(topology.inconsistent_edges, 0U) << topology.Summary();
    EXPECT_EQ(topology.invalid_indices, 0U) << topology.Summary();
    if (topology.non_manifold_vertices > 0) {
      ::testing::Test::RecordProperty("live_mesh_pinched_vertices",
                                      static_cast<int>(topology.non_manifold_vertices));
      std::fprintf(stderr, "note: live mesh from the back-end has %llu pinched vertices\n",
                   static_cast<unsigned long long>(topology.non_manifold_vertices));
    }
  }
  EXPECT_TRUE(metadata.origin.valid);  // the generated drives have a geodetic origin
  if (sequence != nullptr) *sequence = metadata.sequence;
  return mesh;
}

}  // namespace edgecarve::testing
