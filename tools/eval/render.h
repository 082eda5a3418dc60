// Z-buffer rasterisation of a triangle mesh into a pinhole camera, for
// visibility tests and for pictures of the mesh.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/pose.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve::eval {

// Depth along the optical axis (z, metres) of the nearest triangle whose
// interior covers each pixel centre; infinity and triangle -1 where none.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;
  std::vector<std::int32_t> triangle;

  float DepthAt(int u, int v) const { return depth[static_cast<std::size_t>(v) * width + u]; }
  std::int32_t TriangleAt(int u, int v) const {
    return triangle[static_cast<std::size_t>(v) * width + u];
  }
};

// Triangles are clipped at near_m in front of the camera; both windings are
// drawn (the mesh's orientation plays no part in what is hidden).
DepthImage RenderDepth(const TriangleMesh& mesh, const PinholeIntrinsics& intrinsics,
                       const Rigid3d& camera_from_world, double near_m = 0.1);

// Whether a point of triangle `triangle` (or -1 for any) is the visible
// surface at its pixel: it lies on the rendered triangle there, or no
// deeper than the rendered depth by relative_tolerance of its own depth.
bool IsVisible(const DepthImage& depth, const PinholeIntrinsics& intrinsics,
               const Eigen::Vector3d& point_in_camera, std::int64_t triangle,
               double relative_tolerance);

// A grey picture of the mesh seen from the camera, shaded by the angle
// between the view ray and each face (black where empty). With a camera
// image given (same size), it is drawn above the render for comparison.
// Throws InputError when the PNG cannot be written.
void WriteShadedView(const TriangleMesh& mesh, const PinholeIntrinsics& intrinsics,
                     const Rigid3d& camera_from_world, const GrayImage* camera_image,
                     const std::filesystem::path& png_path);

}  // namespace edgecarve::eval
