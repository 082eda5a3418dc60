// Binary PLY (little-endian) for meshes and point clouds, with metadata in
// header comments so that every file says where and when it is.
//
// Written layout: "element vertex N" with float x y z (local ENU metres, the
// GeoOrigin in the comments), "element face M" with "list uchar int
// vertex_indices". Reading accepts binary little-endian and ASCII PLY with
// float or double coordinates and any list types, and ignores unknown
// properties.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "core/common/geo.h"
#include "core/common/time.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

struct PlyMetadata {
  GeoOrigin origin;                         // "comment edgecarve origin lat lon alt"
  std::string frame = "enu";                // "comment edgecarve frame enu" (or "kitti_odometry")
  TimestampNs time_ns = 0;                  // "comment edgecarve time_ns N"
  std::uint64_t sequence = 0;               // "comment edgecarve sequence N"
  std::vector<std::string> extra_comments;  // free text, one per comment line
};
// On reading, fields absent from the file keep the defaults above except
// `frame`, which is left empty: a file without a frame comment (written by
// another tool) has an unknown convention, and callers decide what to do.

// Writes the mesh (faces omitted when `mesh.triangles` is empty and
// `points_only` is true). Throws InputError naming `where` on stream failure.
// points_only writes no face element whatever the mesh holds; a triangle
// index out of range throws std::invalid_argument.
void WritePly(const TriangleMesh& mesh, const PlyMetadata& metadata, std::ostream& out,
              bool points_only = false);

// Convenience: serialise to a byte string (for sockets and atomic writes).
std::string EncodePly(const TriangleMesh& mesh, const PlyMetadata& metadata,
                      bool points_only = false);

// Reads a PLY mesh or point cloud. Throws InputError("<where>[:line]", reason)
// on malformed, truncated or inconsistent input (face index out of range,
// counts larger than the data, unsupported format).
TriangleMesh ReadPly(std::istream& in, const std::string& where, PlyMetadata* metadata = nullptr);
TriangleMesh ReadPlyFile(const std::filesystem::path& path, PlyMetadata* metadata = nullptr);

// A point cloud with optional per-point attributes, for viewers and
// analysis tools (error clouds coloured by distance, front-end points).
// Each attribute is empty or holds exactly one entry per point.
struct PlyPointCloud {
  std::vector<Eigen::Vector3d> points;              // point_in_world, metres
  std::vector<std::array<std::uint8_t, 3>> colors;  // "red green blue" uchar
  // "property float <name>", in this order; names are single tokens.
  std::vector<std::pair<std::string, std::vector<float>>> scalars;

  // Values of the named scalar, or nullptr.
  const std::vector<float>* Scalar(const std::string& name) const;
};

// Writes "element vertex N" with float x y z, then the float scalars, then
// uchar red green blue when colours are present. Throws std::invalid_argument
// when an attribute's size differs from the point count or a name is not a
// single token, InputError on stream failure.
void WritePlyPointCloud(const PlyPointCloud& cloud, const PlyMetadata& metadata, std::ostream& out);
std::string EncodePlyPointCloud(const PlyPointCloud& cloud, const PlyMetadata& metadata);

// Reads the vertices of any PLY this module reads (faces are ignored):
// "red green blue" become colours when all three are present, every other
// non-list vertex property other than x y z a float scalar. Same errors as
// ReadPly.
PlyPointCloud ReadPlyPointCloud(std::istream& in, const std::string& where,
                                PlyMetadata* metadata = nullptr);
PlyPointCloud ReadPlyPointCloudFile(const std::filesystem::path& path,
                                    PlyMetadata* metadata = nullptr);

}  // namespace edgecarve
