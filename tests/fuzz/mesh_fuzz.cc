// PLY meshes and point clouds (snapshots read back, meshes from other tools).
#include <sstream>
#include <string>

#include "core/common/error.h"
#include "core/mesh/ply.h"
#include "tests/fuzz/fuzz_targets.h"

namespace edgecarve::fuzz {

void FuzzPly(std::string_view data) {
  const std::string text(data);
  try {
    std::istringstream in(text);
    PlyMetadata metadata;
    const TriangleMesh mesh = ReadPly(in, "fuzz.ply", &metadata);
    for (const auto& t : mesh.triangles) {
      for (const std::uint32_t v : t) Require(v < mesh.vertices.size(), "face index out of range");
    }
    // A mesh that was read must be writable and read back with the same shape
    // (a file without a frame comment reads with an empty frame, which the
    // writer refuses by contract; callers pick one).
    if (metadata.frame.empty()) metadata.frame = "enu";
    std::istringstream encoded(EncodePly(mesh, metadata));
    const TriangleMesh again = ReadPly(encoded, "fuzz-encoded.ply");
    Require(again.vertices.size() == mesh.vertices.size() &&
                again.triangles.size() == mesh.triangles.size(),
            "PLY mesh does not round-trip");
  } catch (const InputError&) {
  }
  try {
    std::istringstream in(text);
    const PlyPointCloud cloud = ReadPlyPointCloud(in, "fuzz.ply");
    Require(cloud.colors.empty() || cloud.colors.size() == cloud.points.size(), "colour count");
    for (const auto& [name, values] : cloud.scalars) {
      Require(values.size() == cloud.points.size(), "scalar '" + name + "' count");
    }
  } catch (const InputError&) {
  }
}

}  // namespace edgecarve::fuzz
