// edgecarve-eval: compares a mesh with the ground truth of the drive it was
// built from. See docs/EVALUATION.md.
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>

#include "core/carving/map_export.h"
#include "core/common/error.h"
#include "core/common/time.h"
#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tools/eval/artifacts.h"
#include "tools/eval/distance.h"
#include "tools/eval/free_space.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/metrics.h"
#include "tools/eval/movers.h"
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
  --snap-to-truth M    diagnostic bound, not a score: first move every mesh vertex
                       within M metres of a ground-truth point onto the nearest
                       one (what perfectly placed points would give)
  --json               print one JSON line instead of the summary
  --out-dir DIR        write error_cloud.ply, error_topdown.png and view.png there
  --error-cloud FILE   ground-truth points coloured by error (PLY)
  --top-down FILE      top-down error map (PNG)
  --view FILE          camera image above a render of the mesh from that camera (PNG)
  --view-frame K       frame of the rendered view (default: middle of the range)
  --color-max M        error shown as the top colour (default 2 x threshold)
  --pixel M            metres per pixel of the top-down map (default 0.1)

Free space (docs/EVALUATION.md, "Free space"):
  --no-free-space      skip the free-space tests
  --free-space-tau M   agree band around a return, metres (default 0.5)
  --ray-stride K       use every K-th in-view return of each scan (default 1: all)
  --body-box X0 X1 Y0 Y1 Z0 Z1
                       vehicle body box in camera-0 metres (x right, y down,
                       z forward; default -0.9 0.9 0 H-0.25 -3 1 with H the
                       camera height above the road estimated from the scans)
  --corridor-frames A:B  frames of the corridor sweep (default: the used frames
                       but the first 5)
  --gt-pixel-step K    exact-surface rays on every K-th pixel (default 4)
  --blocked-view-frame K  also draw frame K's returns by class (needs --out-dir;
                       may be repeated)

Movers (docs/EVALUATION.md, "Movers"; generated drives with --traffic):
  --movers FILE        mover boxes (default: DRIVE/movers.txt when it exists)
  --no-movers          skip the mover figures
  --map FILE           back-end input (edgecarve-map-input, e.g. from
                       edgecarve-frontend-bench --export-map): points on movers
  --removed FILE       points removed as moving (edgecarve-carving-drive --removed-out):
                       how many lie on movers (needs --map)
  --removed-view-frame K  draw the --removed points over frame K's image
                       (needs --out-dir; may be repeated; also without movers.txt)
  --mover-near M       surface within M of a mover's past box (default 0.5)
  --mover-clearance M  and farther than M from the static surface (default 0.5)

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
  bool no_free_space = false;
  FreeSpaceOptions free_space_options;
  std::optional<BodyBox> body_box;
  std::optional<FrameRange> corridor_frames;
  std::vector<std::size_t> blocked_view_frames;
  fs::path movers;
  bool no_movers = false;
  fs::path map;
  fs::path removed;
  std::vector<std::size_t> removed_view_frames;
  MoverOptions mover_options;
  std::optional<double> snap_to_truth_m;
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
    if (flag == "--no-free-space") {
      args->no_free_space = true;
      continue;
    }
    if (flag == "--no-movers") {
      args->no_movers = true;
      continue;
    }
    if (flag == "--body-box") {
      if (i + 6 >= argc) return "--body-box needs six numbers";
      BodyBox box;
      double* fields[6] = {&box.x_min, &box.x_max, &box.y_min, &box.y_max, &box.z_min, &box.z_max};
      for (double* field : fields) {
        const std::string_view value = argv[++i];
        if (!ParseValue(value, field))
          return "bad value '" + std::string(value) + "' for --body-box";
      }
      if (std::string reason = box.Check(); !reason.empty()) return reason;
      args->body_box = box;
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
    } else if (flag == "--snap-to-truth") {
      double metres = 0.0;
      ok = ParseValue(value, &metres) && metres > 0.0;
      if (ok) args->snap_to_truth_m = metres;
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
      args->free_space_options.num_threads = args->eval_options.num_threads;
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
    } else if (flag == "--free-space-tau") {
      ok = ParseValue(value, &args->free_space_options.tau_m);
    } else if (flag == "--ray-stride") {
      ok = ParseValue(value, &args->free_space_options.ray_stride);
    } else if (flag == "--gt-pixel-step") {
      ok = ParseValue(value, &args->free_space_options.gt_pixel_step);
    } else if (flag == "--corridor-frames") {
      args->corridor_frames = ParseFrameRange(value);
      ok = args->corridor_frames.has_value();
    } else if (flag == "--blocked-view-frame") {
      std::size_t k = 0;
      ok = ParseValue(value, &k);
      args->blocked_view_frames.push_back(k);
    } else if (flag == "--movers") {
      args->movers = value;
    } else if (flag == "--map") {
      args->map = value;
    } else if (flag == "--removed") {
      args->removed = value;
    } else if (flag == "--removed-view-frame") {
      std::size_t k = 0;
      ok = ParseValue(value, &k);
      args->removed_view_frames.push_back(k);
    } else if (flag == "--mover-near") {
      ok = ParseValue(value, &args->mover_options.near_m);
    } else if (flag == "--mover-clearance") {
      ok = ParseValue(value, &args->mover_options.static_clearance_m);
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
  args->free_space_options.max_range_m = args->gt_options.max_range_m;
  if (std::string reason = args->free_space_options.Check(); !reason.empty()) return reason;
  if (std::string reason = args->mover_options.Check(); !reason.empty()) return reason;
  if (!args->removed_view_frames.empty() && (args->out_dir.empty() || args->removed.empty())) {
    return "--removed-view-frame needs --out-dir and --removed";
  }
  if (!args->blocked_view_frames.empty() && args->out_dir.empty()) {
    return "--blocked-view-frame needs --out-dir";
  }
  if (!args->out_dir.empty()) {
    if (args->error_cloud.empty()) args->error_cloud = args->out_dir / "error_cloud.ply";
    if (args->top_down.empty()) args->top_down = args->out_dir / "error_topdown.png";
    if (args->view.empty()) args->view = args->out_dir / "view.png";
  }
  return "";
}

// The free-space tests (docs/EVALUATION.md, "Free space") and their pictures.
FreeSpaceReport RunFreeSpace(const Arguments& args, const KittiRawDrive& drive,
                             const TriangleMesh& mesh, const GroundTruth& gt,
                             const TriangleMesh* gt_mesh, std::vector<std::string>* notes) {
  const TimestampNs start = MonotonicNowNs();
  const FreeSpaceOptions& options = args.free_space_options;
  FreeSpaceReport report;
  report.tau_m = options.tau_m;
  report.ray_stride = options.ray_stride;
  report.gt_pixel_step = options.gt_pixel_step;
  const MeshRayCaster caster(mesh);
  // edgecarve-sim --no-lidar writes no scans; the exact surface still works.
  const bool has_scans = fs::exists(drive.VelodynePath(gt.views.front().frame));
  std::optional<LaserRayTests> laser;
  if (has_scans) {
    laser = LaserFreeSpace(
        gt.views, gt.intrinsics,
        [&](std::size_t i) { return DriveLaserScan(drive, gt.views[i].frame); }, caster, options);
    report.laser = laser->laser;
    report.camera = laser->camera;
    // The exact surface where there is one, else the scans' returns.
    std::optional<TriangleDistance> to_surface;
    std::optional<PointDistance> to_returns;
    if (gt_mesh != nullptr) {
      to_surface.emplace(*gt_mesh);
    } else {
      to_returns.emplace(gt.points);
    }
    report.laser_off_surface = BlockedOffSurface(
        *laser, gt.views,
        [&](const Eigen::Vector3d& p) {
          return to_surface ? to_surface->Nearest(p).distance : to_returns->Nearest(p).distance;
        },
        options.tau_m, options.num_threads);
  } else {
    notes->push_back("no Velodyne scans: laser and camera free-space tests skipped");
  }

  const std::size_t first = gt.views.front().frame;
  const std::size_t last = gt.views.back().frame + 1;
  FrameRange sweep = args.corridor_frames.value_or(FrameRange{first + 5, last});
  if (sweep.first < sweep.last.value_or(drive.NumFrames())) {
    const std::vector<CameraView> views = ViewsOf(drive, sweep);
    BodyBox box;
    if (args.body_box) {
      box = *args.body_box;
      report.camera_height_source = "body_box";
    } else {
      std::optional<double> height;
      if (has_scans) {
        height = EstimateCameraHeight(
            views, [&](std::size_t i) { return DriveLaserScan(drive, views[i].frame); });
      }
      report.camera_height_m = height.value_or(options.default_camera_height_m);
      report.camera_height_source = height ? "velodyne" : "default";
      box = BodyBox::ForCameraHeight(report.camera_height_m);
    }
    std::vector<Rigid3d> poses;
    for (const CameraView& view : views) poses.push_back(view.world_from_camera);
    report.corridor = DrivenCorridor(mesh, poses, box);
    report.corridor->first_frame = views.front().frame;
    report.corridor->last_frame = views.back().frame + 1;
  } else {
    notes->push_back(
        "driven corridor skipped: no frame left after the first 5 (--corridor-frames)");
  }

  if (gt_mesh != nullptr) {
    report.gt_surface = SurfaceFreeSpace(*gt_mesh, gt.intrinsics, gt.views, caster, options);
  }

  if (laser && !args.out_dir.empty()) {
    std::vector<std::size_t> frames = args.blocked_view_frames;
    if (!laser->laser.worst.empty()) {
      frames.push_back(laser->laser.per_frame[laser->laser.worst.front()].frame);
    }
    frames.push_back(gt.views[gt.views.size() / 2].frame);
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    for (const std::size_t frame : frames) {
      GrayImage image;
      try {
        image = drive.LoadImage(frame);
      } catch (const InputError& error) {
        notes->push_back(std::string("free-space view without camera image: ") + error.what());
      }
      char name[64];
      std::snprintf(name, sizeof(name), "free_space_frame_%04zu.png", frame);
      const fs::path path = args.out_dir / name;
      WriteFreeSpaceView(*laser, frame - first, gt.intrinsics, image.empty() ? nullptr : &image,
                         path);
      report.pictures.push_back(path.string());
    }
    const fs::path top = args.out_dir / "free_space_topdown.png";
    WriteBlockedTopDown(mesh, *laser, gt.views, gt.max_range_m, args.metres_per_pixel, top);
    report.pictures.push_back(top.string());
  }
  report.seconds = NanosToSeconds(MonotonicNowNs() - start);
  return report;
}

int Run(const Arguments& args) {
  const TimestampNs start = MonotonicNowNs();
  const KittiRawDrive drive = KittiRawDrive::Open(args.drive);
  PlyMetadata mesh_metadata;
  TriangleMesh mesh = ReadPlyFile(args.mesh, &mesh_metadata);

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
  if (args.snap_to_truth_m) {
    std::size_t moved = 0;
    mesh = SnappedToTruth(mesh, gt, *args.snap_to_truth_m, &moved);
    char note[160];
    std::snprintf(note, sizeof note,
                  "diagnostic: %zu of %zu vertices moved onto the ground truth (within %.2f m)",
                  moved, mesh.vertices.size(), *args.snap_to_truth_m);
    info.notes.emplace_back(note);
  }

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
  std::optional<FreeSpaceReport> free_space;
  if (!args.no_free_space) {
    for (const std::size_t k : args.blocked_view_frames) {
      if (k < info.first_frame || k >= info.last_frame) {
        std::cerr << "edgecarve-eval: --blocked-view-frame " << k << " is not among the frames "
                  << info.first_frame << ":" << info.last_frame << "\n";
        return kExitUsage;
      }
    }
    free_space = RunFreeSpace(args, drive, mesh, gt, gt_mesh ? &*gt_mesh : nullptr, &info.notes);
  }
  std::optional<MoversReport> movers;
  const fs::path movers_file =
      !args.movers.empty() ? args.movers : fs::path(args.drive) / "movers.txt";
  if (!args.no_movers && (!args.movers.empty() || fs::exists(movers_file))) {
    std::vector<MapUpdate> map;
    if (!args.map.empty()) {
      std::ifstream in(args.map);
      if (!in) throw InputError(args.map.string(), "cannot open: " + ErrnoText(errno));
      map = ReadMapInput(in, args.map.string());
    }
    std::optional<std::vector<PointId>> removed;
    if (!args.removed.empty()) removed = ReadRemovedPointIds(args.removed);
    movers = MoverFigures(ReadMovers(movers_file), info.first_frame, info.last_frame, mesh, map,
                          gt_mesh ? &*gt_mesh : nullptr, args.mover_options,
                          removed ? &*removed : nullptr);
    movers->file = movers_file.string();
    if (!gt_mesh) info.notes.push_back("mover figures without --gt-mesh: no static clearance");
  }
  if (!args.removed_view_frames.empty()) {
    std::vector<Eigen::Vector3d> positions;
    ReadRemovedPointIds(args.removed, &positions);
    for (const std::size_t k : args.removed_view_frames) {
      if (k >= drive.NumFrames()) {
        std::cerr << "edgecarve-eval: --removed-view-frame " << k << " is beyond the drive\n";
        return kExitUsage;
      }
      GrayImage image;
      try {
        image = drive.LoadImage(k);
      } catch (const InputError& error) {
        info.notes.push_back(std::string("removed-points view without camera image: ") +
                             error.what());
      }
      char name[64];
      std::snprintf(name, sizeof(name), "removed_points_frame_%04zu.png", k);
      WritePointsView(positions, drive.Intrinsics(), drive.WorldFromCamera(k).inverse(),
                      image.empty() ? nullptr : &image,
                      "frame " + std::to_string(k) + ", " + std::to_string(positions.size()) +
                          " points removed as moving",
                      args.out_dir / name);
      info.notes.push_back("picture " + (args.out_dir / name).string());
    }
  }
  info.seconds = NanosToSeconds(MonotonicNowNs() - start);
  const FreeSpaceReport* free_space_report = free_space ? &*free_space : nullptr;
  const MoversReport* movers_report = movers ? &*movers : nullptr;
  if (args.json) {
    std::cout << JsonLine(info, gt, result, free_space_report, movers_report) << std::endl;
  } else {
    std::cout << SummaryText(info, gt, result, free_space_report, movers_report);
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
