#include "tools/sim/scene.h"

#include <cmath>

namespace edgecarve::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

std::uint32_t SceneMesh::AddMaterial(const Material& material) {
  materials.push_back(material);
  return static_cast<std::uint32_t>(materials.size() - 1);
}

void SceneMesh::BeginPart() {
  ScenePart part;
  part.first_triangle = static_cast<std::uint32_t>(triangles.size());
  part.first_vertex = static_cast<std::uint32_t>(vertices.size());
  parts.push_back(part);
}

void SceneMesh::EndPart() {
  ScenePart& part = parts.back();
  part.num_triangles = static_cast<std::uint32_t>(triangles.size()) - part.first_triangle;
  part.num_vertices = static_cast<std::uint32_t>(vertices.size()) - part.first_vertex;
  for (std::uint32_t i = 0; i < part.num_vertices; ++i) {
    part.box.extend(vertices[part.first_vertex + i]);
  }
  if (part.num_triangles == 0) {
    parts.pop_back();
    return;
  }
  bounds.extend(part.box);
}

void SceneMesh::AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c, const Eigen::Vector2d& uva,
                            const Eigen::Vector2d& uvb, const Eigen::Vector2d& uvc,
                            std::uint32_t material) {
  if ((b - a).cross(c - a).squaredNorm() < 1e-12) return;
  SceneTriangle t;
  const auto base = static_cast<std::uint32_t>(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  t.v = {base, base + 1, base + 2};
  t.uv = {uva, uvb, uvc};
  t.material = material;
  triangles.push_back(t);
}

void SceneMesh::AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c, const Eigen::Vector3d& d,
                        const std::array<Eigen::Vector2d, 4>& uv, std::uint32_t material) {
  // Shared corners keep the quad watertight in gt_mesh.ply.
  const bool first = (b - a).cross(c - a).squaredNorm() >= 1e-12;
  const bool second = (c - a).cross(d - a).squaredNorm() >= 1e-12;
  if (!first || !second) {
    if (first) AddTriangle(a, b, c, uv[0], uv[1], uv[2], material);
    if (second) AddTriangle(a, c, d, uv[0], uv[2], uv[3], material);
    return;
  }
  const auto base = static_cast<std::uint32_t>(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  vertices.push_back(d);
  SceneTriangle t;
  t.material = material;
  t.v = {base, base + 1, base + 2};
  t.uv = {uv[0], uv[1], uv[2]};
  triangles.push_back(t);
  t.v = {base, base + 2, base + 3};
  t.uv = {uv[0], uv[2], uv[3]};
  triangles.push_back(t);
}

void SceneMesh::AddRect(const Eigen::Vector3d& o, const Eigen::Vector3d& right,
                        const Eigen::Vector3d& up, std::uint32_t material,
                        const Eigen::Vector2d& uv0) {
  const double w = right.norm();
  const double h = up.norm();
  AddQuad(
      o, o + right, o + right + up, o + up,
      {uv0, uv0 + Eigen::Vector2d(w, 0), uv0 + Eigen::Vector2d(w, h), uv0 + Eigen::Vector2d(0, h)},
      material);
}

void SceneMesh::Clear() {
  vertices.clear();
  triangles.clear();
  materials.clear();
  parts.clear();
  bounds.setEmpty();
}

void AddBox(SceneMesh* mesh, const Eigen::Vector3d& corner, const Eigen::Matrix3d& axes,
            const Eigen::Vector3d& size, const std::array<std::uint32_t, 6>& face_material) {
  const Eigen::Vector3d x = axes.col(0) * size.x();
  const Eigen::Vector3d y = axes.col(1) * size.y();
  const Eigen::Vector3d z = axes.col(2) * size.z();
  const Eigen::Vector3d& c = corner;
  if (face_material[0] != kNoFace) mesh->AddRect(c + x, y, z, face_material[0]);
  if (face_material[1] != kNoFace) mesh->AddRect(c + y, -y, z, face_material[1]);
  if (face_material[2] != kNoFace) mesh->AddRect(c + y + x, -x, z, face_material[2]);
  if (face_material[3] != kNoFace) mesh->AddRect(c, x, z, face_material[3]);
  if (face_material[4] != kNoFace) mesh->AddRect(c + z, x, y, face_material[4]);
  if (face_material[5] != kNoFace) mesh->AddRect(c + y, x, -y, face_material[5]);
}

void AddCylinder(SceneMesh* mesh, const Eigen::Vector3d& base, const Eigen::Matrix3d& axes,
                 double radius, double height, int sides, std::uint32_t material, bool top_cap) {
  const Eigen::Vector3d up = axes.col(2) * height;
  auto rim = [&](int i) {
    const double a = 2.0 * kPi * i / sides;
    return Eigen::Vector3d(base + radius * (std::cos(a) * axes.col(0) + std::sin(a) * axes.col(1)));
  };
  const double step = 2.0 * kPi * radius / sides;
  for (int i = 0; i < sides; ++i) {
    const Eigen::Vector3d p0 = rim(i);
    const Eigen::Vector3d p1 = rim(i + 1);
    mesh->AddQuad(p0, p1, p1 + up, p0 + up,
                  {Eigen::Vector2d(i * step, 0), Eigen::Vector2d((i + 1) * step, 0),
                   Eigen::Vector2d((i + 1) * step, height), Eigen::Vector2d(i * step, height)},
                  material);
    if (top_cap) {
      const Eigen::Vector3d top = base + up;
      const Eigen::Vector2d uv0 = radius * Eigen::Vector2d(std::cos(2.0 * kPi * i / sides),
                                                           std::sin(2.0 * kPi * i / sides));
      const Eigen::Vector2d uv1 = radius * Eigen::Vector2d(std::cos(2.0 * kPi * (i + 1) / sides),
                                                           std::sin(2.0 * kPi * (i + 1) / sides));
      mesh->AddTriangle(top, p0 + up, p1 + up, Eigen::Vector2d(0, 0), uv0, uv1, material);
    }
  }
}

void AddEllipsoid(SceneMesh* mesh, const Eigen::Vector3d& centre, double rx, double rz, int rings,
                  int segments, std::uint32_t material) {
  auto point = [&](int ring, int segment) {
    const double lat = -kPi / 2.0 + kPi * ring / rings;
    const double lon = 2.0 * kPi * segment / segments;
    return Eigen::Vector3d(centre + Eigen::Vector3d(rx * std::cos(lat) * std::cos(lon),
                                                    rx * std::cos(lat) * std::sin(lon),
                                                    rz * std::sin(lat)));
  };
  auto uv = [&](int ring, int segment) {
    return Eigen::Vector2d(2.0 * kPi * rx * segment / segments, kPi * rz * ring / rings);
  };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      mesh->AddQuad(point(r, s), point(r, s + 1), point(r + 1, s + 1), point(r + 1, s),
                    {uv(r, s), uv(r, s + 1), uv(r + 1, s + 1), uv(r + 1, s)}, material);
    }
  }
}

}  // namespace edgecarve::sim
