// Scene geometry of the simulator: triangle meshes with procedural
// materials, grouped into parts with bounding boxes for culling.
//
// Orientation: every triangle is counter-clockwise seen from free space, as
// in core/mesh/triangle_mesh.h, so the renderer culls back faces and
// gt_mesh.ply is consistently oriented. Texture coordinates are metres on
// the surface (u to the right seen from outside, v up for vertical faces).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace edgecarve::sim {

enum class Pattern : std::uint8_t {
  kPlain,    // albedo with value noise
  kFacade,   // windows, frames and a door on a plastered wall
  kRoad,     // asphalt with lane markings, u = path arc length, v = lateral offset
  kPaving,   // sidewalk slabs with joints
  kGlass,    // dark glass with a vertical reflection gradient
  kSign,     // shop sign: bright board with dark letter blocks
  kFoliage,  // high-contrast leaf noise
};

struct Material {
  Pattern pattern = Pattern::kPlain;
  float albedo = 0.5f;
  float noise_amplitude = 0.0f;  // relative albedo modulation
  float noise_scale_m = 0.1f;    // lattice spacing of the noise, m
  float reflectance = 0.3f;      // lidar reflectance in [0, 1]
  std::uint32_t seed = 0;
  // Pattern parameters (see materials.cc for each pattern's meaning).
  std::array<float, 8> param{};
};

struct SceneTriangle {
  std::array<std::uint32_t, 3> v{};
  std::array<Eigen::Vector2d, 3> uv;
  std::uint32_t material = 0;
};

struct ScenePart {
  std::uint32_t first_triangle = 0, num_triangles = 0;
  std::uint32_t first_vertex = 0, num_vertices = 0;
  Eigen::AlignedBox3d box;
};

struct SceneMesh {
  std::vector<Eigen::Vector3d> vertices;  // world frame (or object frame for dynamic objects)
  std::vector<SceneTriangle> triangles;
  std::vector<Material> materials;
  std::vector<ScenePart> parts;
  Eigen::AlignedBox3d bounds;

  std::uint32_t AddMaterial(const Material& material);
  // Parts group the triangles added between BeginPart() and EndPart().
  void BeginPart();
  void EndPart();
  // Rectangle o, o+right, o+right+up, o+up; right x up points to free space.
  // Texture coordinates start at uv0 and grow in metres along right and up.
  void AddRect(const Eigen::Vector3d& o, const Eigen::Vector3d& right, const Eigen::Vector3d& up,
               std::uint32_t material, const Eigen::Vector2d& uv0 = Eigen::Vector2d::Zero());
  // Quad a, b, c, d counter-clockwise from free space with explicit uvs;
  // degenerate halves are dropped.
  void AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
               const Eigen::Vector3d& d, const std::array<Eigen::Vector2d, 4>& uv,
               std::uint32_t material);
  void AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector2d& uva, const Eigen::Vector2d& uvb,
                   const Eigen::Vector2d& uvc, std::uint32_t material);
  void Clear();
};

inline constexpr std::uint32_t kNoFace = 0xffffffffu;

// Box spanned from `corner` by size.x * ex, size.y * ey, size.z * ez (ex, ey,
// ez right-handed orthonormal). face_material: +x, -x, +y, -y, +z, -z;
// kNoFace skips a face (e.g. the bottom on the ground).
void AddBox(SceneMesh* mesh, const Eigen::Vector3d& corner, const Eigen::Matrix3d& axes,
            const Eigen::Vector3d& size, const std::array<std::uint32_t, 6>& face_material);
// Prism around `base` (bottom centre) along axes.col(2), `sides` faces, top cap only.
void AddCylinder(SceneMesh* mesh, const Eigen::Vector3d& base, const Eigen::Matrix3d& axes,
                 double radius, double height, int sides, std::uint32_t material, bool top_cap);
// Ellipsoid with radii (rx, rx, rz) centred at `centre`, latitude-longitude tessellation.
void AddEllipsoid(SceneMesh* mesh, const Eigen::Vector3d& centre, double rx, double rz, int rings,
                  int segments, std::uint32_t material);

}  // namespace edgecarve::sim
