// Metrics of edgecarve-eval: a mesh against a ground truth.
//
//  - ground truth -> mesh (completeness, the paper's measure): for each
//    ground-truth point the unsigned distance to the nearest mesh triangle;
//  - mesh -> ground truth (accuracy): area-weighted samples of the mesh
//    inside some used camera's view, each to the nearest ground-truth point
//    (Velodyne) or triangle (exact surface);
//  - precision / recall / F-score at a threshold, as in Tanks and Temples;
//  - the mesh's topology.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "core/mesh/triangle_mesh.h"
#include "tools/eval/artifacts.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/sampling.h"

namespace edgecarve::eval {

struct EvalOptions {
  double fscore_threshold_m = 0.5;           // distance below which a point counts as matched, m
  double mesh_samples_per_m2 = 100.0;        // density of the mesh samples (reverse direction)
  std::size_t max_mesh_samples = 2'000'000;  // cap on mesh samples
  std::uint64_t seed = 1;                    // mesh sampling seed
  int num_threads = 2;
  double origin_tolerance_m = 1.0;  // largest accepted shift between mesh and drive origins, m
  // Smallest accepted share of the mesh samples near the cameras that lie
  // inside some camera image within range (CheckInView). A mesh built from
  // the evaluated frames has most of its nearby surface in view; one in
  // camera coordinates whose box happens to overlap has almost none (the
  // pipeline's meshes: 96.5-99.7 %; a pipeline mesh moved into camera
  // coordinates: 0.1-1.0 %, docs/EVALUATION.md).
  double min_in_view_fraction = 0.10;

  std::string Check() const;
};

struct ErrorStats {
  std::size_t count = 0;
  double mean = 0.0;
  double median = 0.0;
  double rmse = 0.0;
  double p90 = 0.0;
  double max = 0.0;
};
// Quantiles by linear interpolation between order statistics.
ErrorStats ComputeStats(const std::vector<double>& values);

struct EvalResult {
  ErrorStats gt_to_mesh;
  ErrorStats mesh_to_gt;
  double precision = 0.0;  // fraction of mesh samples within the threshold of the ground truth
  double recall = 0.0;     // fraction of ground-truth points within the threshold of the mesh
  double fscore = 0.0;
  double threshold_m = 0.0;
  TopologyReport topology;
  double mesh_area_m2 = 0.0;
  std::size_t mesh_samples = 0;             // all samples of the mesh
  std::size_t mesh_samples_in_view = 0;     // those inside some view
  std::size_t mesh_samples_reverse = 0;     // those used for the reverse direction
  bool reverse_cropped = false;             // reverse limited to what the sensor observed
  std::string reverse_reference;            // "velodyne points" or "gt mesh"
  std::vector<double> gt_errors;            // per ground-truth point, metres
  SurfaceSamples view_samples;              // the mesh samples used for the reverse direction
  std::optional<ArtifactReport> artifacts;  // filled by the caller (needs the sensor data)
};

// Empty when the mesh can be compared with the ground truth, else why not:
// no triangles, another frame convention or origin in its metadata, or a
// bounding box that misses the ground truth altogether. Notes for the
// user that do not block (e.g. a file without frame comment) go to *notes.
std::string CheckComparable(const TriangleMesh& mesh, const PlyMetadata& metadata,
                            const GroundTruth& gt, const EvalOptions& options,
                            std::vector<std::string>* notes);

// Empty when enough of the mesh near the cameras is in view
// (options.min_in_view_fraction of the samples SampleMeshInView drew), else
// why not: the bounding-box test of CheckComparable cannot see a mesh in
// another frame whose box still overlaps the drive's.
std::string CheckInView(const SurfaceSamples& view_samples, const EvalOptions& options);

// Requires CheckComparable() to have passed and a non-empty ground truth.
// gt_mesh, when given, is the exact surface for the reverse direction.
EvalResult Evaluate(const TriangleMesh& mesh, const GroundTruth& gt, const TriangleMesh* gt_mesh,
                    const EvalOptions& options);

// The same in two steps, so that sensor evidence about the samples can
// crop the reverse direction: mesh samples near the cameras and inside the
// image of some view within range ...
SurfaceSamples SampleMeshInView(const TriangleMesh& mesh, const GroundTruth& gt,
                                const EvalOptions& options);
// ... and the metrics, the reverse direction using only the samples whose
// evidence is not kNoEvidence when `evidence` is given (one per sample).
EvalResult Evaluate(const TriangleMesh& mesh, const GroundTruth& gt, const TriangleMesh* gt_mesh,
                    SurfaceSamples view_samples, const std::vector<std::uint8_t>* evidence,
                    const EvalOptions& options);

// Diagnostic bound, not a score: `mesh` with every vertex that lies within
// max_m of a ground-truth point moved onto the nearest one, same triangles.
// Evaluating it tells how much of a figure the accuracy of the points
// explains and how much the connectivity (which triangles join them).
// *moved receives the number of vertices moved.
TriangleMesh SnappedToTruth(const TriangleMesh& mesh, const GroundTruth& gt, double max_m,
                            std::size_t* moved);

}  // namespace edgecarve::eval
