#include "tools/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tools/sim/materials.h"

namespace edgecarve::sim {
namespace {

constexpr std::uint32_t kSky = 0xffffffffu;
constexpr double kNear = 0.1;      // m
constexpr double kFar = 400.0;     // m
constexpr double kCullMargin = 2;  // px beyond the image border

}  // namespace

Renderer::Renderer(const PinholeIntrinsics& intrinsics, int supersampling, Lighting lighting)
    : intrinsics_(intrinsics),
      ss_(supersampling),
      lighting_(lighting),
      sw_(intrinsics.width * supersampling),
      sh_(intrinsics.height * supersampling),
      depth_(static_cast<std::size_t>(sw_) * sh_),
      id_(static_cast<std::size_t>(sw_) * sh_) {}

void Renderer::Render(const std::vector<const SceneMesh*>& meshes, const Rigid3d& world_from_camera,
                      float weight, std::vector<float>* accumulator) {
  const int w = intrinsics_.width, h = intrinsics_.height;
  if (accumulator->empty()) accumulator->assign(static_cast<std::size_t>(w) * h, 0.0f);
  std::fill(depth_.begin(), depth_.end(), 0.0f);
  std::fill(id_.begin(), id_.end(), kSky);
  prepared_.clear();

  const Rigid3d camera_from_world = world_from_camera.inverse();
  up_in_camera_ = camera_from_world.linear() * Eigen::Vector3d::UnitZ();
  const double fx = intrinsics_.fx, fy = intrinsics_.fy, cx = intrinsics_.cx, cy = intrinsics_.cy;
  // Frustum half-spaces a . p >= 0 in the camera frame.
  const double m = 0.5 + kCullMargin;
  const Eigen::Vector4d planes[6] = {{fx, 0, cx + m, 0}, {-fx, 0, w - 1 + m - cx, 0},
                                     {0, fy, cy + m, 0}, {0, -fy, h - 1 + m - cy, 0},
                                     {0, 0, 1, -kNear},  {0, 0, -1, kFar}};

  for (int mi = 0; mi < static_cast<int>(meshes.size()); ++mi) {
    const SceneMesh& mesh = *meshes[mi];
    if (camera_vertices_.size() < mesh.vertices.size())
      camera_vertices_.resize(mesh.vertices.size());
    for (const ScenePart& part : mesh.parts) {
      Eigen::Vector3d corners[8];
      for (int c = 0; c < 8; ++c) {
        corners[c] =
            camera_from_world * part.box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
      }
      bool culled = false;
      for (const Eigen::Vector4d& plane : planes) {
        bool all_out = true;
        for (const Eigen::Vector3d& c : corners) {
          all_out = all_out && plane.head<3>().dot(c) + plane.w() < 0.0;
        }
        culled = culled || all_out;
      }
      if (culled) continue;
      for (std::uint32_t v = part.first_vertex; v < part.first_vertex + part.num_vertices; ++v) {
        camera_vertices_[v] = camera_from_world * mesh.vertices[v];
      }
      for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles;
           ++t) {
        Prepare(mi, mesh, t, camera_vertices_, world_from_camera.linear());
      }
    }
  }

  // Resolve: one shading per distinct triangle in the pixel.
  const int n = ss_ * ss_;
  const float inv_n = 1.0f / static_cast<float>(n);
  std::uint32_t ids[16];
  int counts[16];
  double sum_x[16], sum_y[16];
  for (int y = 0; y < h; ++y) {
    float* out = accumulator->data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const std::uint32_t* row0 = id_.data() + (static_cast<std::size_t>(y) * ss_) * sw_ + x * ss_;
      const std::uint32_t first = row0[0];
      bool uniform = true;
      for (int j = 0; j < ss_ && uniform; ++j) {
        const std::uint32_t* row = row0 + static_cast<std::size_t>(j) * sw_;
        for (int i = 0; i < ss_; ++i) uniform = uniform && row[i] == first;
      }
      float value;
      if (uniform) {
        value = first == kSky ? Sky(x, y) : Shade(prepared_[first], x, y);
      } else {
        int distinct = 0;
        for (int j = 0; j < ss_; ++j) {
          const std::uint32_t* row = row0 + static_cast<std::size_t>(j) * sw_;
          for (int i = 0; i < ss_; ++i) {
            const double sx = x + (i + 0.5) / ss_ - 0.5;
            const double sy = y + (j + 0.5) / ss_ - 0.5;
            int k = 0;
            while (k < distinct && ids[k] != row[i]) ++k;
            if (k == distinct) {
              ids[k] = row[i];
              counts[k] = 0;
              sum_x[k] = sum_y[k] = 0.0;
              ++distinct;
            }
            ++counts[k];
            sum_x[k] += sx;
            sum_y[k] += sy;
          }
        }
        value = 0.0f;
        for (int k = 0; k < distinct; ++k) {
          const double px = sum_x[k] / counts[k], py = sum_y[k] / counts[k];
          const float v = ids[k] == kSky ? Sky(px, py) : Shade(prepared_[ids[k]], px, py);
          value += v * static_cast<float>(counts[k]) * inv_n;
        }
      }
      out[x] += weight * value;
    }
  }
}

void Renderer::Prepare(int mesh_index, const SceneMesh& mesh, std::uint32_t triangle,
                       const std::vector<Eigen::Vector3d>& camera_vertices,
                       const Eigen::Matrix3d& world_from_camera_r) {
  const SceneTriangle& tri = mesh.triangles[triangle];
  const Eigen::Vector3d& p0 = camera_vertices[tri.v[0]];
  const Eigen::Vector3d& p1 = camera_vertices[tri.v[1]];
  const Eigen::Vector3d& p2 = camera_vertices[tri.v[2]];
  const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
  const Eigen::Vector3d normal = e1.cross(e2);
  const double c = normal.dot(p0);
  // Back faces and faces seen edge-on (the camera in their plane).
  if (!(c < -1e-9 * normal.norm())) return;

  // Clip against the near plane.
  Eigen::Vector3d in[3] = {p0, p1, p2};
  Eigen::Vector3d clipped[4];
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % 3];
    const bool a_in = a.z() >= kNear, b_in = b.z() >= kNear;
    if (a_in) clipped[count++] = a;
    if (a_in != b_in) clipped[count++] = a + (b - a) * ((kNear - a.z()) / (b.z() - a.z()));
  }
  if (count < 3) return;

  const double fx = intrinsics_.fx, fy = intrinsics_.fy, cx = intrinsics_.cx, cy = intrinsics_.cy;
  Eigen::Vector2d polygon[4];
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d& q = clipped[i];
    const double px = fx * q.x() / q.z() + cx, py = fy * q.y() / q.z() + cy;
    polygon[i] = Eigen::Vector2d(ss_ * (px + 0.5) - 0.5, ss_ * (py + 0.5) - 0.5);
    min_x = std::min(min_x, polygon[i].x());
    max_x = std::max(max_x, polygon[i].x());
    min_y = std::min(min_y, polygon[i].y());
    max_y = std::max(max_y, polygon[i].y());
  }
  if (max_x < 0.0 || max_y < 0.0 || min_x > sw_ - 1 || min_y > sh_ - 1) return;

  Prepared p;
  p.material = &mesh.materials[tri.material];
  p.mesh = mesh_index;
  p.triangle = triangle;
  p.iz[1] = normal.x() / (fx * c);
  p.iz[2] = normal.y() / (fy * c);
  p.iz[0] = (normal.z() - normal.x() * cx / fx - normal.y() * cy / fy) / c;
  // Texture coordinates are affine on the plane: t(P) = g . P + g0.
  Eigen::Matrix3d rows;
  rows.row(0) = e1.transpose();
  rows.row(1) = e2.transpose();
  rows.row(2) = normal.transpose();
  const Eigen::Matrix3d rows_inv = rows.inverse();
  auto affine = [&](int k, double* out) {
    const Eigen::Vector3d g =
        rows_inv * Eigen::Vector3d(tri.uv[1][k] - tri.uv[0][k], tri.uv[2][k] - tri.uv[0][k], 0.0);
    const double g0 = tri.uv[0][k] - g.dot(p0);
    out[1] = g.x() / fx + g0 * p.iz[1];
    out[2] = g.y() / fy + g0 * p.iz[2];
    out[0] = g.z() - g.x() * cx / fx - g.y() * cy / fy + g0 * p.iz[0];
  };
  affine(0, p.uz);
  affine(1, p.vz);
  const Eigen::Vector3d normal_world = (world_from_camera_r * normal).normalized();
  const double lambert = std::max(0.0, normal_world.dot(lighting_.sun_direction));
  p.light = static_cast<float>(lighting_.ambient * (0.85 + 0.15 * normal_world.z()) +
                               lighting_.direct * lambert);
  const auto id = static_cast<std::uint32_t>(prepared_.size());
  prepared_.push_back(p);
  Rasterize(polygon, count, prepared_.back(), id);
}

void Renderer::Rasterize(const Eigen::Vector2d* polygon, int n, const Prepared& p,
                         std::uint32_t id) {
  // 1/z at sample (X, Y), whose pixel coordinates are ((X + 0.5) / S - 0.5, ...).
  const double off = 0.5 / ss_ - 0.5;
  const double bx = p.iz[1] / ss_, by = p.iz[2] / ss_;
  const double a = p.iz[0] + p.iz[1] * off + p.iz[2] * off;
  double min_y = 1e300, max_y = -1e300;
  for (int i = 0; i < n; ++i) {
    min_y = std::min(min_y, polygon[i].y());
    max_y = std::max(max_y, polygon[i].y());
  }
  const int y0 = std::max(0, static_cast<int>(std::ceil(min_y)));
  const int y1 = std::min(sh_ - 1, static_cast<int>(std::floor(max_y)));
  for (int y = y0; y <= y1; ++y) {
    double xl = 1e300, xr = -1e300;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector2d e0 = polygon[i], e1 = polygon[(i + 1) % n];
      // Canonical order: both triangles sharing an edge compute the same x.
      if (e0.y() > e1.y() || (e0.y() == e1.y() && e0.x() > e1.x())) std::swap(e0, e1);
      if (y < e0.y() || y > e1.y()) continue;
      if (e1.y() == e0.y()) {
        xl = std::min(xl, e0.x());
        xr = std::max(xr, e1.x());
      } else {
        const double x = e0.x() + (y - e0.y()) * (e1.x() - e0.x()) / (e1.y() - e0.y());
        xl = std::min(xl, x);
        xr = std::max(xr, x);
      }
    }
    if (xl > xr) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(xl)));
    const int x1 = std::min(sw_ - 1, static_cast<int>(std::floor(xr)));
    float* depth = depth_.data() + static_cast<std::size_t>(y) * sw_;
    std::uint32_t* ids = id_.data() + static_cast<std::size_t>(y) * sw_;
    double z = a + bx * x0 + by * y;
    for (int x = x0; x <= x1; ++x) {
      const auto zf = static_cast<float>(z);
      if (zf > depth[x]) {
        depth[x] = zf;
        ids[x] = id;
      }
      z += bx;
    }
  }
}

float Renderer::Shade(const Prepared& p, double x, double y) const {
  const double iz = p.iz[0] + p.iz[1] * x + p.iz[2] * y;
  const double inv = 1.0 / iz;
  const double u = (p.uz[0] + p.uz[1] * x + p.uz[2] * y) * inv;
  const double v = (p.vz[0] + p.vz[1] * x + p.vz[2] * y) * inv;
  const double dudx = (p.uz[1] - u * p.iz[1]) * inv, dudy = (p.uz[2] - u * p.iz[2]) * inv;
  const double dvdx = (p.vz[1] - v * p.iz[1]) * inv, dvdy = (p.vz[2] - v * p.iz[2]) * inv;
  const double fu = std::abs(dudx) + std::abs(dudy);
  const double fv = std::abs(dvdx) + std::abs(dvdy);
  return p.light * ShadeMaterial(*p.material, u, v, fu, fv);
}

float Renderer::Sky(double x, double y) const {
  const Eigen::Vector3d d((x - intrinsics_.cx) / intrinsics_.fx,
                          (y - intrinsics_.cy) / intrinsics_.fy, 1.0);
  const double e = up_in_camera_.dot(d) / d.norm();
  if (e < 0.0) return static_cast<float>(0.6 * lighting_.sky_horizon);
  return static_cast<float>(lighting_.sky_horizon +
                            (lighting_.sky_zenith - lighting_.sky_horizon) * std::sqrt(e));
}

std::optional<Eigen::Vector3d> Renderer::SurfacePointInCamera(double x, double y) const {
  const int px = std::clamp(static_cast<int>(std::lround(x)), 0, intrinsics_.width - 1);
  const int py = std::clamp(static_cast<int>(std::lround(y)), 0, intrinsics_.height - 1);
  const std::size_t index = static_cast<std::size_t>(py * ss_ + ss_ / 2) * sw_ +
                            static_cast<std::size_t>(px * ss_ + ss_ / 2);
  if (id_[index] == kSky) return std::nullopt;
  const Prepared& p = prepared_[id_[index]];
  const double z = 1.0 / (p.iz[0] + p.iz[1] * x + p.iz[2] * y);
  return Eigen::Vector3d(z * (x - intrinsics_.cx) / intrinsics_.fx,
                         z * (y - intrinsics_.cy) / intrinsics_.fy, z);
}

Renderer::Hit Renderer::HitAt(int x, int y) const {
  const std::size_t index = static_cast<std::size_t>(y * ss_ + ss_ / 2) * sw_ +
                            static_cast<std::size_t>(x * ss_ + ss_ / 2);
  Hit hit;
  if (id_[index] == kSky) return hit;
  hit.mesh = prepared_[id_[index]].mesh;
  hit.triangle = prepared_[id_[index]].triangle;
  return hit;
}

}  // namespace edgecarve::sim
