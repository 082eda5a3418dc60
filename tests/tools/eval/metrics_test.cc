#include "tools/eval/metrics.h"

#include <gtest/gtest.h>

#include "tests/tools/eval/synthetic_scene.h"
#include "tests/tools/eval/test_meshes.h"

namespace edgecarve::eval {
namespace {

std::vector<Eigen::Vector3d> GridPoints(double half, double step, double z) {
  std::vector<Eigen::Vector3d> points;
  for (double x = -half; x <= half + 1e-9; x += step) {
    for (double y = -half; y <= half + 1e-9; y += step) points.emplace_back(x, y, z);
  }
  return points;
}

PlyMetadata EnuMetadata() {
  PlyMetadata metadata;
  metadata.frame = "enu";
  metadata.origin = {49.0, 8.4, 110.0, true};
  return metadata;
}

TEST(Metrics, StatsOfKnownValues) {
  const ErrorStats s = ComputeStats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4U);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.p90, 3.7);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_EQ(ComputeStats({}).count, 0U);
}

TEST(Metrics, PlaneAboveGroundTruthGivesItsOffset) {
  const GroundTruth gt = testing::GroundTruthOf(GridPoints(5.0, 0.25, 0.0));
  const TriangleMesh mesh = testing::Square(-6, 6, -6, 6, 0.2, 4);
  EvalOptions options;
  ASSERT_EQ(CheckComparable(mesh, EnuMetadata(), gt, options, nullptr), "");
  const EvalResult r = Evaluate(mesh, gt, nullptr, options);
  EXPECT_NEAR(r.gt_to_mesh.mean, 0.2, 1e-12);
  EXPECT_NEAR(r.gt_to_mesh.p90, 0.2, 1e-12);
  EXPECT_NEAR(r.gt_to_mesh.rmse, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(r.recall, 1.0);
  EXPECT_NEAR(r.mesh_area_m2, 144.0, 1e-9);
  EXPECT_NEAR(static_cast<double>(r.mesh_samples), 14400.0, 1.0);
  EXPECT_EQ(r.mesh_samples_in_view, r.mesh_samples);  // the camera sees about +-10 m, all of it
  // Mesh samples beyond the ground truth's 5 m square are farther than 0.5 m.
  EXPECT_LT(r.precision, 1.0);
  EXPECT_GT(r.precision, 0.5);
  EXPECT_GE(r.mesh_to_gt.mean, 0.2);
  EXPECT_EQ(r.reverse_reference, "velodyne points");
  EXPECT_EQ(r.topology.components, 1U);
  EXPECT_TRUE(r.topology.IsOrientedManifold());

  EvalOptions tight = options;
  tight.fscore_threshold_m = 0.1;
  const EvalResult t = Evaluate(mesh, gt, nullptr, tight);
  EXPECT_DOUBLE_EQ(t.recall, 0.0);
  EXPECT_DOUBLE_EQ(t.precision, 0.0);
  EXPECT_DOUBLE_EQ(t.fscore, 0.0);
}

// The diagnostic bound: the square 0.2 m above the ground-truth plane,
// snapped within 0.3 m, lies on it and scores (almost) no error; within
// 0.1 m nothing moves.
TEST(Metrics, SnappingToTheTruthMovesOnlyVerticesWithinReach) {
  const GroundTruth gt = testing::GroundTruthOf(GridPoints(5.0, 0.25, 0.0));
  const TriangleMesh mesh = testing::Square(-5, 5, -5, 5, 0.2, 4);
  std::size_t moved = 0;
  const TriangleMesh near = SnappedToTruth(mesh, gt, 0.1, &moved);
  EXPECT_EQ(moved, 0U);
  EXPECT_EQ(near.vertices, mesh.vertices);
  const TriangleMesh snapped = SnappedToTruth(mesh, gt, 0.3, &moved);
  EXPECT_EQ(moved, mesh.vertices.size());
  EXPECT_EQ(snapped.triangles, mesh.triangles);
  for (const auto& v : snapped.vertices) EXPECT_DOUBLE_EQ(v.z(), 0.0);
  EvalOptions options;
  const EvalResult result = Evaluate(snapped, gt, nullptr, options);
  EXPECT_LT(result.gt_to_mesh.mean, 1e-9);
}

TEST(Metrics, ExactSurfaceReverseDirection) {
  const TriangleMesh gt_mesh = testing::Square(-5, 5, -5, 5, 0.0, 2);
  const GroundTruth gt = testing::GroundTruthOf(GridPoints(5.0, 0.5, 0.0));
  const TriangleMesh mesh = testing::Square(-5, 5, -5, 5, 0.3, 3);
  const EvalResult r = Evaluate(mesh, gt, &gt_mesh, EvalOptions{});
  EXPECT_EQ(r.reverse_reference, "gt mesh");
  EXPECT_NEAR(r.mesh_to_gt.mean, 0.3, 1e-12);
  EXPECT_NEAR(r.mesh_to_gt.max, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(r.precision, 1.0);
  EXPECT_DOUBLE_EQ(r.fscore, 1.0);
}

TEST(Metrics, SamplingIsDeterministic) {
  const GroundTruth gt = testing::GroundTruthOf(GridPoints(5.0, 0.5, 0.0));
  TriangleMesh mesh = testing::Square(-5, 5, -5, 5, 0.0, 3);
  for (auto& v : mesh.vertices) v.z() = 0.1 * std::sin(v.x()) * v.y();
  const EvalResult a = Evaluate(mesh, gt, nullptr, EvalOptions{});
  const EvalResult b = Evaluate(mesh, gt, nullptr, EvalOptions{});
  EXPECT_EQ(a.mesh_to_gt.mean, b.mesh_to_gt.mean);
  EXPECT_EQ(a.gt_to_mesh.mean, b.gt_to_mesh.mean);
  EvalOptions other;
  other.seed = 2;
  EXPECT_NE(Evaluate(mesh, gt, nullptr, other).mesh_to_gt.mean, a.mesh_to_gt.mean);
}

TEST(Metrics, IncomparableMeshesAreRejectedWithAReason) {
  const GroundTruth gt = testing::GroundTruthOf(GridPoints(5.0, 0.5, 0.0));
  const TriangleMesh mesh = testing::Square(-5, 5, -5, 5, 0.0, 1);
  const EvalOptions options;
  std::vector<std::string> notes;

  EXPECT_EQ(CheckComparable(TriangleMesh{}, EnuMetadata(), gt, options, &notes),
            "the mesh has no triangles");

  PlyMetadata odometry = EnuMetadata();
  odometry.frame = "kitti_odometry";
  EXPECT_EQ(CheckComparable(mesh, odometry, gt, options, &notes),
            "the mesh is in frame convention 'kitti_odometry' but the ground truth is in 'enu'");

  PlyMetadata elsewhere = EnuMetadata();
  elsewhere.origin.latitude_deg += 0.001;  // about 111 m north
  const std::string shifted = CheckComparable(mesh, elsewhere, gt, options, &notes);
  EXPECT_NE(shifted.find("geodetic origin is 111."), std::string::npos) << shifted;

  TriangleMesh far = mesh;
  for (auto& v : far.vertices) v.x() += 5000.0;
  const std::string no_overlap = CheckComparable(far, PlyMetadata{}, gt, options, &notes);
  EXPECT_NE(no_overlap.find("does not overlap the ground truth"), std::string::npos) << no_overlap;

  PlyMetadata foreign;  // no edgecarve comments at all: allowed, with a note
  foreign.frame.clear();
  notes.clear();
  EXPECT_EQ(CheckComparable(mesh, foreign, gt, options, &notes), "");
  ASSERT_EQ(notes.size(), 1U);
  EXPECT_NE(notes[0].find("no 'comment edgecarve frame'"), std::string::npos);

  const GroundTruth empty = testing::GroundTruthOf({});
  EXPECT_NE(CheckComparable(mesh, EnuMetadata(), empty, options, &notes)
                .find("the ground truth is empty"),
            std::string::npos);
}

TEST(Metrics, AMeshAlmostEntirelyOutOfViewIsRejected) {
  EvalOptions options;
  SurfaceSamples samples;
  samples.drawn = 1000;
  samples.points.resize(100);  // 10 % in view: accepted at the default 10 %
  EXPECT_EQ(CheckInView(samples, options), "");
  samples.points.resize(99);
  const std::string why = CheckInView(samples, options);
  EXPECT_NE(why.find("only 99 of the 1000 mesh samples near the cameras (9.90 %)"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("another frame"), std::string::npos) << why;
  samples.drawn = 0;
  samples.points.clear();
  EXPECT_NE(CheckInView(samples, options).find("no part of the mesh lies within range"),
            std::string::npos);
  options.min_in_view_fraction = 0.0;  // the check switched off
  EXPECT_EQ(CheckInView(samples, options), "");
  options.min_in_view_fraction = 1.5;
  EXPECT_EQ(options.Check(), "min_in_view_fraction must be in [0, 1]");
}

TEST(Metrics, OptionChecks) {
  EvalOptions options;
  EXPECT_EQ(options.Check(), "");
  options.fscore_threshold_m = 0.0;
  EXPECT_NE(options.Check(), "");
  GroundTruthOptions gt_options;
  EXPECT_EQ(gt_options.Check(), "");
  gt_options.max_range_m = -1.0;
  EXPECT_NE(gt_options.Check(), "");
}

}  // namespace
}  // namespace edgecarve::eval
