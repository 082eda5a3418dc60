// edgecarve-eval: compares a mesh with the ground truth of the drive it was
// built from. See docs/EVALUATION.md.
#include <charconv>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/error.h"
#include "core/common/time.h"
#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tools/eval/artifacts.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/metrics.h"
#include "tools/eval/outputs.h"
#include "tools/eval/render.h"

namespace {

namespace fs = std::filesystem;
using namespace edgecarve;
using namespace edgecarve::eval;

constexpr int kExitRejected = 1;  // the mesh cannot be compared, or bad input
constexpr int kExitUsage = 2;

constexpr const char* kUsage = R"(usage: edgecarve-eval --drive DIR --mesh MESH.ply [options]

Compares a mesh with the ground truth of the KITTI-layout drive it was built
from: the Velodyne scans of the frames used (or, with --gt-mesh, the exact
surface of a generated drive).

  --drive DIR          KITTI raw drive folder (..._drive_NNNN_sync)
  --mesh FILE          mesh to evaluate (PLY, world frame of the drive)
  --gt-mesh FILE       exact ground-truth surface (edgecarve-sim's gt_mesh.ply)
  --frames A:B         frames A..B-1 of the drive (default: all)
  --max-range M        ground truth within M metres of the camera (default 30)
  --voxel M            ground-truth voxel size, metres (default 0.1; 0 = none)
  --threshold M        F-score distance threshold, metres (default 0.5)
  --density N          mesh samples per square metre (default 100)
  --min-in-view F      refuse a mesh when less than this share of its samples
                       near the cameras is in view (default 0.1; 0 = never)
  --seed N             sampling seed (default 1)
  --threads N          worker threads (default 2)
  --artifact-margin M  free-space margin of the critical-artifact count, metres (default 1)
  --artifact-min-area A  smallest counted artifact, square metres (default 0.5)
  --no-artifacts       skip the critical-artifact count
  --reverse-all        Velodyne ground truth: mesh -> gt over all mesh samples in
                       view, not only those the scans measured
  --json               print one JSON line instead of the summary
  --out-dir DIR        write error_cloud.ply, error_topdown.png and view.png there
  --error-cloud FILE   ground-truth points coloured by error (PLY)
  --top-down FILE      top-down error map (PNG)
  --view FILE          camera image above a render of the mesh from that camera (PNG)
  --view-frame K       frame of the rendered view (default: middle of the range)
  --color-max M        error shown as the top colour (default 2 x threshold)
  --pixel M            metres per pixel of the top-down map (default 0.1)

Exit status: 0 evaluated, 1 the mesh cannot be compared (empty, another frame
convention, no overlap, almost nothing in view) or an input is unreadable, 2 usage error.
)";

struct Arguments {
  fs::path drive;
  fs::path mesh;
  fs::path gt_mesh;
  FrameRange frames;
  GroundTruthOptions gt_options;
  EvalOptions eval_options;
  ArtifactOptions artifact_options;
  bool no_artifacts = false;
  bool reverse_all = false;
  bool json = false;
  fs::path out_dir;
  fs::path error_cloud;
  fs::path top_down;
  fs::path view;
  std::optional<std::size_t> view_frame;
  std::optional<double> color_max_m;
  double metres_per_pixel = 0.1;
};

template <typename T>
bool ParseValue(std::string_view text, T* value) {
  const auto result = std::from_chars(text.data(), text.data() + text.size(), *value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

// Empty on success, else the message for the user.
std::string ParseArguments(int argc, char** argv, Arguments* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    if (flag == "--help" || flag == "-h") return "help";
    if (flag == "--json") {
      args->json = true;
      continue;
    }
    if (flag == "--no-artifacts") {
      args->no_artifacts = true;
      continue;
    }
    if (flag == "--reverse-all") {
      args->reverse_all = true;
      continue;
    }
    if (i + 1 >= argc) return "missing value after " + std::string(flag);
    const std::string_view value = argv[++i];
    bool ok = true;
    if (flag == "--drive") {
      args->drive = value;
    } else if (flag == "--mesh") {
      args->mesh = value;
    } else if (flag == "--gt-mesh") {
      args->gt_mesh = value;
    } else if (flag == "--frames") {
      const auto range = ParseFrameRange(value);
      ok = range.has_value();
      if (ok) args->frames = *range;
    } else if (flag == "--max-range") {
      ok = ParseValue(value, &args->gt_options.max_range_m);
    } else if (flag == "--voxel") {
      ok = ParseValue(value, &args->gt_options.voxel_m);
    } else if (flag == "--threshold") {
      ok = ParseValue(value, &args->eval_options.fscore_threshold_m);
    } else if (flag == "--min-in-view") {
      ok = ParseValue(value, &args->eval_options.min_in_view_fraction);
    } else if (flag == "--density") {
      ok = ParseValue(value, &args->eval_options.mesh_samples_per_m2);
    } else if (flag == "--seed") {
      ok = ParseValue(value, &args->eval_options.seed);
      args->gt_options.seed = args->eval_options.seed;
    } else if (flag == "--threads") {
      ok = ParseValue(value, &args->eval_options.num_threads);
      args->gt_options.num_threads = args->eval_options.num_threads;
      args->artifact_options.num_threads = args->eval_options.num_threads;
    } else if (flag == "--artifact-margin") {
      ok = ParseValue(value, &args->artifact_options.free_space_margin_m);
    } else if (flag == "--artifact-min-area") {
      ok = ParseValue(value, &args->artifact_options.min_area_m2);
    } else if (flag == "--out-dir") {
      args->out_dir = value;
    } else if (flag == "--error-cloud") {
      args->error_cloud = value;
    } else if (flag == "--top-down") {
      args->top_down = value;
    } else if (flag == "--view") {
      args->view = value;
    } else if (flag == "--view-frame") {
      std::size_t k = 0;
      ok = ParseValue(value, &k);
      args->view_frame = k;
    } else if (flag == "--color-max") {
      double m = 0.0;
      ok = ParseValue(value, &m) && m > 0.0;
      args->color_max_m = m;
    } else if (flag == "--pixel") {
      ok = ParseValue(value, &args->metres_per_pixel) && args->metres_per_pixel > 0.0;
    } else {
      return "unknown option " + std::string(flag);
    }
    if (!ok) return "bad value '" + std::string(value) + "' for " + std::string(flag);
  }
  if (args->drive.empty()) return "--drive is required";
  if (args->mesh.empty()) return "--mesh is required";
  if (std::string reason = args->gt_options.Check(); !reason.empty()) return reason;
  if (std::string reason = args->eval_options.Check(); !reason.empty()) return reason;
  if (std::string reason = args->artifact_options.Check(); !reason.empty()) return reason;
  if (!args->out_dir.empty()) {
    if (args->error_cloud.empty()) args->error_cloud = args->out_dir / "error_cloud.ply";
    if (args->top_down.empty()) args->top_down = args->out_dir / "error_topdown.png";
    if (args->view.empty()) args->view = args->out_dir / "view.png";
  }
  return "";
}

int Run(const Arguments& args) {
  const TimestampNs start = MonotonicNowNs();
  const KittiRawDrive drive = KittiRawDrive::Open(args.drive);
  PlyMetadata mesh_metadata;
  const TriangleMesh mesh = ReadPlyFile(args.mesh, &mesh_metadata);

  std::optional<TriangleMesh> gt_mesh;
  GroundTruth gt;
  if (!args.gt_mesh.empty()) {
    PlyMetadata gt_metadata;
    gt_mesh = ReadPlyFile(args.gt_mesh, &gt_metadata);
    if (!gt_metadata.frame.empty() && gt_metadata.frame != "enu") {
      std::cerr << "edgecarve-eval: " << args.gt_mesh.string() << " is in frame '"
                << gt_metadata.frame << "', the drive in 'enu'\n";
      return kExitRejected;
    }
    if (gt_mesh->empty()) {
      std::cerr << "edgecarve-eval: " << args.gt_mesh.string() << " has no triangles\n";
      return kExitRejected;
    }
    gt = MeshGroundTruth(drive, *gt_mesh, args.frames, args.gt_options);
  } else {
    gt = VelodyneGroundTruth(drive, args.frames, args.gt_options);
  }

  RunInfo info;
  info.drive = args.drive.string();
  info.mesh = args.mesh.string();
  info.gt_mesh = args.gt_mesh.string();
  info.first_frame = gt.views.front().frame;
  info.last_frame = gt.views.back().frame + 1;
  info.voxel_m = args.gt_options.voxel_m;
  info.max_range_m = args.gt_options.max_range_m;
  info.gt_raw_points = gt.raw_points;

  const std::string reason =
      CheckComparable(mesh, mesh_metadata, gt, args.eval_options, &info.notes);
  if (!reason.empty()) {
    std::cerr << "edgecarve-eval: cannot evaluate " << args.mesh.string() << ": " << reason << "\n";
    return kExitRejected;
  }
  // The Velodyne's evidence about each mesh sample gives the artifact count
  // and keeps the reverse direction to what the scans measured (their
  // vertical field of view leaves tall structures without ground truth).
  SurfaceSamples samples = SampleMeshInView(mesh, gt, args.eval_options);
  if (const std::string why = CheckInView(samples, args.eval_options); !why.empty()) {
    std::cerr << "edgecarve-eval: cannot evaluate " << args.mesh.string() << ": " << why << "\n";
    return kExitRejected;
  }
  std::vector<std::uint8_t> evidence;
  if (gt_mesh) {
    if (!args.no_artifacts) {
      evidence = FreeSpaceFromSurface(*gt_mesh, gt.intrinsics, gt.views, samples.points,
                                      gt.max_range_m, args.artifact_options);
    }
  } else if (!args.no_artifacts || !args.reverse_all) {
    evidence = FreeSpaceFromVelodyne(drive, gt.views, samples.points, gt.max_range_m,
                                     args.artifact_options);
  }
  const bool crop = !gt_mesh && !args.reverse_all;
  EvalResult result = Evaluate(mesh, gt, gt_mesh ? &*gt_mesh : nullptr, std::move(samples),
                               crop ? &evidence : nullptr, args.eval_options);
  if (!args.no_artifacts) {
    result.artifacts =
        CountArtifacts(mesh, result.view_samples, evidence, gt.views, args.artifact_options);
  }
  const double color_max = args.color_max_m.value_or(2.0 * args.eval_options.fscore_threshold_m);
  if (!args.out_dir.empty()) fs::create_directories(args.out_dir);
  if (!args.error_cloud.empty()) {
    PlyMetadata metadata;
    metadata.origin = gt.origin;
    metadata.frame = gt.frame;
    metadata.extra_comments.push_back("edgecarve-eval ground truth coloured by error of " +
                                      args.mesh.filename().string());
    WriteErrorCloud(gt, result.gt_errors, color_max, metadata, args.error_cloud);
  }
  if (!args.top_down.empty()) {
    WriteTopDownErrorMap(gt, result.gt_errors, color_max, args.metres_per_pixel, args.top_down);
  }
  if (!args.view.empty()) {
    const std::size_t k = args.view_frame.value_or(gt.views[gt.views.size() / 2].frame);
    if (k >= drive.NumFrames()) {
      std::cerr << "edgecarve-eval: --view-frame " << k << " is beyond the drive's "
                << drive.NumFrames() << " frames\n";
      return kExitUsage;
    }
    // A drive without images (edgecarve-sim --no-images) still gets the render.
    GrayImage image;
    try {
      image = drive.LoadImage(k);
    } catch (const InputError& error) {
      info.notes.push_back(std::string("view without camera image: ") + error.what());
    }
    WriteShadedView(mesh, drive.Intrinsics(), drive.WorldFromCamera(k).inverse(),
                    image.empty() ? nullptr : &image, args.view);
  }
  info.seconds = NanosToSeconds(MonotonicNowNs() - start);
  if (args.json) {
    std::cout << JsonLine(info, gt, result) << std::endl;
  } else {
    std::cout << SummaryText(info, gt, result);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  const std::string error = ParseArguments(argc, argv, &args);
  if (error == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (!error.empty()) {
    std::cerr << "edgecarve-eval: " << error << "\n\n" << kUsage;
    return kExitUsage;
  }
  try {
    return Run(args);
  } catch (const InputError& e) {
    std::cerr << "edgecarve-eval: " << e.what() << "\n";
    return kExitRejected;
  } catch (const std::exception& e) {
    std::cerr << "edgecarve-eval: " << e.what() << "\n";
    return kExitRejected;
  }
}
