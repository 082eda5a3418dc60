#include "tools/eval/render.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/error.h"

namespace edgecarve::eval {
namespace {

// Clips the triangle (camera coordinates) against z >= near: zero, one or
// two triangles, as a polygon of up to four corners.
int ClipNear(const Eigen::Vector3d corners[3], double near, Eigen::Vector3d out[4]) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d& a = corners[i];
    const Eigen::Vector3d& b = corners[(i + 1) % 3];
    const bool a_in = a.z() >= near;
    const bool b_in = b.z() >= near;
    if (a_in) out[n++] = a;
    if (a_in != b_in) {
      const double t = (near - a.z()) / (b.z() - a.z());
      out[n++] = a + t * (b - a);
    }
  }
  return n;
}

// Fills the pixels whose centres lie inside the projected triangle,
// interpolating 1/z linearly in the image (perspective-correct depth).
template <typename Write>
void RasteriseTriangle(const PinholeIntrinsics& k, const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Write& write) {
  const Eigen::Vector2d pa(k.fx * a.x() / a.z() + k.cx, k.fy * a.y() / a.z() + k.cy);
  const Eigen::Vector2d pb(k.fx * b.x() / b.z() + k.cx, k.fy * b.y() / b.z() + k.cy);
  const Eigen::Vector2d pc(k.fx * c.x() / c.z() + k.cx, k.fy * c.y() / c.z() + k.cy);
  const double area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
  if (std::abs(area) < 1e-12) return;
  const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({pa.x(), pb.x(), pc.x()}))));
  const int u1 =
      std::min(k.width - 1, static_cast<int>(std::floor(std::max({pa.x(), pb.x(), pc.x()}))));
  const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({pa.y(), pb.y(), pc.y()}))));
  const int v1 =
      std::min(k.height - 1, static_cast<int>(std::floor(std::max({pa.y(), pb.y(), pc.y()}))));
  const double inv_a = 1.0 / a.z();
  const double inv_b = 1.0 / b.z();
  const double inv_c = 1.0 / c.z();
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const Eigen::Vector2d p(u, v);
      // Barycentric weights from signed sub-areas.
      const double wa = ((pb - p).x() * (pc - p).y() - (pb - p).y() * (pc - p).x()) / area;
      const double wb = ((pc - p).x() * (pa - p).y() - (pc - p).y() * (pa - p).x()) / area;
      const double wc = 1.0 - wa - wb;
      if (wa < 0.0 || wb < 0.0 || wc < 0.0) continue;
      const double inverse_depth = wa * inv_a + wb * inv_b + wc * inv_c;
      if (inverse_depth <= 0.0) continue;
      write(u, v, 1.0 / inverse_depth);
    }
  }
}

}  // namespace

DepthImage RenderDepth(const TriangleMesh& mesh, const PinholeIntrinsics& intrinsics,
                       const Rigid3d& camera_from_world, double near_m) {
  DepthImage image;
  image.width = intrinsics.width;
  image.height = intrinsics.height;
  const std::size_t pixels = static_cast<std::size_t>(image.width) * image.height;
  image.depth.assign(pixels, std::numeric_limits<float>::infinity());
  image.triangle.assign(pixels, -1);
  const Eigen::Matrix3d rotation = camera_from_world.linear();
  const Eigen::Vector3d translation = camera_from_world.translation();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    Eigen::Vector3d corners[3];
    bool any_in_front = false;
    for (int i = 0; i < 3; ++i) {
      corners[i] = rotation * mesh.vertices[mesh.triangles[t][i]] + translation;
      any_in_front = any_in_front || corners[i].z() >= near_m;
    }
    if (!any_in_front) continue;
    Eigen::Vector3d polygon[4];
    const int n = ClipNear(corners, near_m, polygon);
    const auto id = static_cast<std::int32_t>(t);
    auto write = [&](int u, int v, double z) {
      const std::size_t at = static_cast<std::size_t>(v) * image.width + u;
      if (z < image.depth[at]) {
        image.depth[at] = static_cast<float>(z);
        image.triangle[at] = id;
      }
    };
    for (int i = 1; i + 1 < n; ++i) {
      RasteriseTriangle(intrinsics, polygon[0], polygon[i], polygon[i + 1], write);
    }
  }
  return image;
}

bool IsVisible(const DepthImage& depth, const PinholeIntrinsics& intrinsics,
               const Eigen::Vector3d& point_in_camera, std::int64_t triangle,
               double relative_tolerance) {
  const auto pixel = intrinsics.Project(point_in_camera);
  if (!pixel || !intrinsics.Contains(*pixel)) return false;
  const int u = std::clamp(static_cast<int>(std::lround(pixel->x())), 0, depth.width - 1);
  const int v = std::clamp(static_cast<int>(std::lround(pixel->y())), 0, depth.height - 1);
  if (triangle >= 0 && depth.TriangleAt(u, v) == triangle) return true;
  const double rendered = depth.DepthAt(u, v);
  return point_in_camera.z() <= rendered + relative_tolerance * point_in_camera.z();
}

void WriteShadedView(const TriangleMesh& mesh, const PinholeIntrinsics& intrinsics,
                     const Rigid3d& camera_from_world, const GrayImage* camera_image,
                     const std::filesystem::path& png_path) {
  const DepthImage depth = RenderDepth(mesh, intrinsics, camera_from_world);
  cv::Mat render(depth.height, depth.width, CV_8UC1, cv::Scalar(0));
  const Eigen::Vector3d camera_centre = camera_from_world.inverse().translation();
  std::vector<float> shade(mesh.triangles.size(), -1.0F);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const std::int32_t t = depth.TriangleAt(u, v);
      if (t < 0) continue;
      if (shade[t] < 0.0F) {
        const auto& tri = mesh.triangles[t];
        const Eigen::Vector3d& a = mesh.vertices[tri[0]];
        const Eigen::Vector3d normal =
            (mesh.vertices[tri[1]] - a).cross(mesh.vertices[tri[2]] - a).normalized();
        const Eigen::Vector3d to_camera = (camera_centre - a).normalized();
        // Headlight shading, two-sided; a floor keeps grazing faces visible.
        shade[t] = static_cast<float>(0.15 + 0.85 * std::abs(normal.dot(to_camera)));
      }
      render.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(std::lround(255.0F * shade[t]));
    }
  }
  cv::Mat picture = render;
  if (camera_image != nullptr && camera_image->width == depth.width &&
      camera_image->height == depth.height) {
    const cv::Mat camera(camera_image->height, camera_image->width, CV_8UC1,
                         const_cast<std::uint8_t*>(camera_image->data()));
    cv::vconcat(camera, render, picture);
  }
  if (!cv::imwrite(png_path.string(), picture)) {
    throw InputError(png_path.string(), "cannot write PNG");
  }
}

}  // namespace edgecarve::eval
