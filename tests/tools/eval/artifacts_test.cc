#include "tools/eval/artifacts.h"

#include <gtest/gtest.h>

#include "tests/tools/eval/synthetic_scene.h"
#include "tests/tools/eval/test_meshes.h"
#include "tools/eval/metrics.h"

namespace edgecarve::eval {
namespace {

void Append(TriangleMesh& mesh, const TriangleMesh& part) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (auto t : part.triangles) mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

TEST(Artifacts, FloatingPiecesInFrontOfTheSurfaceAreCounted) {
  // Wider than the camera's view, so that every pixel sees ground.
  const TriangleMesh ground = testing::Square(-20, 20, -20, 20, 0.0, 8);
  TriangleMesh mesh = ground;
  Append(mesh, testing::Square(2, 4, 2, 4, 4.0, 2));          // 4 m^2 floating mid-air
  Append(mesh, testing::Square(-1, 1, -1, 1, 9.0, 2));        // 4 m^2 right under the camera
  Append(mesh, testing::Square(-5, -4.5, -5, -4.5, 3.0, 1));  // 0.25 m^2: below min area
  Append(mesh, testing::Square(-6, -4, 4, 6, 0.3, 2));        // within the margin of the ground

  const GroundTruth gt = testing::GroundTruthOf({{0, 0, 0}});
  const EvalResult r = Evaluate(mesh, gt, nullptr, EvalOptions{});
  ArtifactOptions options;
  const auto free_space =
      FreeSpaceFromSurface(ground, gt.intrinsics, gt.views, r.view_samples.points, 30.0, options);
  const ArtifactReport report = CountArtifacts(mesh, r.view_samples, free_space, gt.views, options);
  EXPECT_EQ(report.artifacts, 2U);
  EXPECT_EQ(report.artifacts_on_path, 1U);  // the one within 2 m of the camera
  ASSERT_EQ(report.artifact_areas_m2.size(), 2U);
  EXPECT_NEAR(report.artifact_areas_m2[0], 4.0, 0.2);
  EXPECT_NEAR(report.free_space_area_m2, 8.25, 0.3);

  options.min_area_m2 = 0.1;
  EXPECT_EQ(CountArtifacts(mesh, r.view_samples, free_space, gt.views, options).artifacts, 3U);
  options.free_space_margin_m = 5.0;  // the mid-air piece is now within the margin
  const auto lenient =
      FreeSpaceFromSurface(ground, gt.intrinsics, gt.views, r.view_samples.points, 30.0, options);
  EXPECT_EQ(CountArtifacts(mesh, r.view_samples, lenient, gt.views, options).artifacts, 1U);
}

TEST(Artifacts, OptionChecks) {
  ArtifactOptions options;
  EXPECT_EQ(options.Check(), "");
  options.azimuth_bin_deg = 0.0;
  EXPECT_NE(options.Check(), "");
}

}  // namespace
}  // namespace edgecarve::eval
