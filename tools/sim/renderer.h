// Software rasteriser of the scene into linear radiance.
//
// Geometry is rasterised with a z-buffer (1/z per sample) at S x S samples
// per pixel, keeping only a triangle id per sample. The resolve shades each
// pixel once per distinct triangle among its samples (at their centroid,
// weighted by coverage): edge-adaptive supersampling. Texture edges inside a
// triangle are anti-aliased by the materials' box filters over the pixel
// footprint, which the shader gets from the analytic derivatives of the
// perspective-correct texture coordinates.
//
// Pixel convention of core/common/camera.h: pixel (x, y) is centred at (x, y).
// A world point lands exactly at intrinsics.Project(camera_from_world * p).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

#include "core/common/camera.h"
#include "core/common/pose.h"
#include "tools/sim/scene.h"

namespace edgecarve::sim {

struct Lighting {
  Eigen::Vector3d sun_direction =
      Eigen::Vector3d(-0.52, -0.45, 0.72).normalized();  // toward the sun
  double ambient = 0.42;
  double direct = 0.75;
  double sky_horizon = 0.95, sky_zenith = 0.55;
};

class Renderer {
 public:
  Renderer(const PinholeIntrinsics& intrinsics, int supersampling, Lighting lighting = {});

  // Adds weight * radiance of the meshes seen from world_from_camera into
  // *accumulator (width * height floats, row-major; resized when empty).
  void Render(const std::vector<const SceneMesh*>& meshes, const Rigid3d& world_from_camera,
              float weight, std::vector<float>* accumulator);

  // Sample-level result of the last Render, for tests: the mesh index and
  // triangle index seen by the sample nearest to the pixel's centre, or
  // mesh = -1 for sky.
  struct Hit {
    int mesh = -1;
    std::uint32_t triangle = 0;
  };
  Hit HitAt(int x, int y) const;
  // Camera-frame point on the ray through pixel coordinates (x, y), on the
  // surface HitAt reports for the nearest pixel; nullopt for sky.
  std::optional<Eigen::Vector3d> SurfacePointInCamera(double x, double y) const;
  std::size_t TrianglesDrawn() const { return prepared_.size(); }

 private:
  struct Prepared {
    const Material* material;
    float light;
    int mesh;
    std::uint32_t triangle;
    double iz[3];  // 1/z = iz[0] + iz[1] x + iz[2] y, pixel coordinates
    double uz[3];  // u/z, same form
    double vz[3];  // v/z
  };
  void Prepare(int mesh_index, const SceneMesh& mesh, std::uint32_t triangle,
               const std::vector<Eigen::Vector3d>& camera_vertices,
               const Eigen::Matrix3d& world_from_camera_r);
  void Rasterize(const Eigen::Vector2d* polygon, int n, const Prepared& p, std::uint32_t id);
  float Shade(const Prepared& p, double x, double y) const;
  float Sky(double x, double y) const;

  PinholeIntrinsics intrinsics_;
  int ss_;
  Lighting lighting_;
  int sw_, sh_;  // sample grid size
  std::vector<float> depth_;
  std::vector<std::uint32_t> id_;
  std::vector<Prepared> prepared_;
  std::vector<Eigen::Vector3d> camera_vertices_;
  Eigen::Vector3d up_in_camera_ = Eigen::Vector3d::Zero();
};

}  // namespace edgecarve::sim
