// Per-keyframe timing and memory of the carving back-end on a synthetic
// KITTI-like drive (tools/bench; docs/CARVING.md has its figures).
//
//   edgecarve-carving-drive [--keyframes N] [--points P] [--ich 0|1]
//       [--threshold VOTES] [--retire 0|1] [--artifacts-every K] [--report-every K]
//       [--require-traversal 0|1] [--cone-stop METRES] [--removal-spread UPDATES]
//       [--max-shrink-rings N] [--per-update 0|1]
//       [--export FILE] [--rate HZ] [--views MIN-MAX] [--max-rays N] [--input FILE]
//       [--bridge CELLS] [--body 0|1] [--moving 0|1] [--removed-out FILE]
//       [--moving-pass-deg D] [--moving-gap-deg D] [--moving-level N] [--moving-rays N]
//       [--mesh-out PREFIX [--mesh-every K] [--like MESH.ply]]
// --input replays a map-input export (core/carving/map_export.h), e.g. the
// KITTI sample's from edgecarve-frontend-bench --export-map, instead of the
// synthetic drive; --keyframes then caps the number of updates.
// Prints one line per report interval (distance, RSS, live sizes) and a
// final summary: per-stage mean / p99 ms, ray-walk throughput, artifacts;
// --per-update 1 adds each update's stage times. --mesh-out writes the final
// live mesh (PREFIX-live.ply), the boundary of every free cell whether
// manifold or not (PREFIX-free.ply: what O would be without the manifold
// constraint), and with --mesh-every the live mesh every K updates; --like
// copies a PLY's metadata (geodetic origin, frame) so edgecarve-eval takes them.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "core/carving/carver.h"
#include "core/carving/map_export.h"
#include "core/mesh/ply.h"
#include "tools/synthetic_drive/synthetic_drive.h"

namespace {

long CurrentRssKb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  long pages = 0;
  long resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &pages, &resident);
  std::fclose(f);
  return n == 2 ? resident * 4 : -1;
}

long PeakRssKb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

// CPU time of this thread: the machine is shared, so wall time includes
// time other processes held the cores.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[k];
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

class CountingSink : public edgecarve::RetiredSurfaceSink {
 public:
  void Append(const edgecarve::TriangleMesh& chunk) override {
    triangles += chunk.triangles.size();
  }
  std::uint64_t triangles = 0;
};

// Command line; -1 means the library default where noted.
struct DriveArgs {
  int keyframes = 600;
  int points = 1200;
  int ich = 1;
  double threshold = -1.0;
  int require_traversal = 1;
  double cone_stop_m = 0.0;
  int retire = 1;
  int removal_spread = -1;    // -1: the library default
  int max_shrink_rings = -1;  // -1: the library default
  int max_rays = -1;          // -1: the library default
  int bridge = -1;            // -1: the library default
  int body = 1;
  int moving = -1;                // -1: the library default
  double moving_pass_deg = -1.0;  // moving-point options, < 0: the library default
  double moving_gap_deg = -1.0;
  int moving_level = -1;
  int moving_rays = -1;
  std::string removed_path;  // points removed as moving, "update id x y z" lines
  std::string input_path;    // replay exported back-end input instead of the synthetic drive
  int artifacts_every = 0;
  int report_every = 100;
  int per_update = 0;  // 1: one timing line per update
  std::string export_path;
  std::string mesh_out;
  int mesh_every = 0;
  std::string like_path;  // PLY whose metadata (origin, frame) the written meshes copy
  double rate_hz = 10.0;
  int min_views = 5;
  int max_views = 10;
};

constexpr const char* kUsage =
    "usage: edgecarve-carving-drive [--keyframes N] [--points P] [--ich 0|1]\n"
    "  [--threshold VOTES] [--retire 0|1] [--artifacts-every K] [--report-every K]\n"
    "  [--export FILE] [--rate HZ] [--views MIN-MAX] [--max-rays N] [--input FILE]\n"
    "  [--require-traversal 0|1] [--cone-stop METRES] [--removal-spread UPDATES]\n"
    "  [--max-shrink-rings N] [--per-update 0|1] [--bridge CELLS] [--body 0|1] [--moving 0|1] "
    "[--removed-out FILE]\n"
    "  [--moving-pass-deg D] [--moving-gap-deg D] [--moving-level N] [--moving-rays N]\n"
    "  [--mesh-out PREFIX [--mesh-every K] [--like MESH.ply]]\n";

// Returns the exit code when the program is to stop here (help, bad
// arguments), else -1.
int ParseArgs(int argc, char** argv, DriveArgs* a) {
  for (int i = 1; i < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--help" || key == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s needs a value\n%s", key.c_str(), kUsage);
      return 2;
    }
    const char* value = argv[i + 1];
    if (key == "--keyframes")
      a->keyframes = std::atoi(value);
    else if (key == "--points")
      a->points = std::atoi(value);
    else if (key == "--ich")
      a->ich = std::atoi(value);
    else if (key == "--threshold")
      a->threshold = std::atof(value);
    else if (key == "--require-traversal")
      a->require_traversal = std::atoi(value);
    else if (key == "--cone-stop")
      a->cone_stop_m = std::atof(value);
    else if (key == "--retire")
      a->retire = std::atoi(value);
    else if (key == "--removal-spread")
      a->removal_spread = std::atoi(value);
    else if (key == "--max-shrink-rings")
      a->max_shrink_rings = std::atoi(value);
    else if (key == "--artifacts-every")
      a->artifacts_every = std::atoi(value);
    else if (key == "--report-every")
      a->report_every = std::atoi(value);
    else if (key == "--per-update")
      a->per_update = std::atoi(value);
    else if (key == "--mesh-out")
      a->mesh_out = value;
    else if (key == "--bridge")
      a->bridge = std::atoi(value);
    else if (key == "--body")
      a->body = std::atoi(value);
    else if (key == "--moving")
      a->moving = std::atoi(value);
    else if (key == "--moving-pass-deg")
      a->moving_pass_deg = std::atof(value);
    else if (key == "--moving-gap-deg")
      a->moving_gap_deg = std::atof(value);
    else if (key == "--moving-level")
      a->moving_level = std::atoi(value);
    else if (key == "--moving-rays")
      a->moving_rays = std::atoi(value);
    else if (key == "--removed-out")
      a->removed_path = value;
    else if (key == "--like")
      a->like_path = value;
    else if (key == "--mesh-every")
      a->mesh_every = std::atoi(value);
    else if (key == "--export")
      a->export_path = value;
    else if (key == "--input")
      a->input_path = value;
    else if (key == "--max-rays")
      a->max_rays = std::atoi(value);
    else if (key == "--rate")
      a->rate_hz = std::atof(value);
    else if (key == "--views") {
      if (std::sscanf(value, "%d-%d", &a->min_views, &a->max_views) != 2) return 2;
    } else {
      std::fprintf(stderr, "unknown option %s\n%s", key.c_str(), kUsage);
      return 2;
    }
  }
  return -1;
}

edgecarve::CarverOptions CarverOptionsFrom(const DriveArgs& a) {
  edgecarve::CarverOptions options;
  options.inverse_cone_enabled = a.ich != 0;
  if (a.threshold > 0.0) options.free_vote_threshold = a.threshold;
  options.require_traversal = a.require_traversal != 0;
  options.cone_stop_m = a.cone_stop_m;
  options.retirement_enabled = a.retire != 0;
  if (a.removal_spread >= 0) options.retire_removal_spread = a.removal_spread;
  if (a.max_shrink_rings >= 0) options.max_shrink_rings = a.max_shrink_rings;
  if (a.max_rays >= 0) options.max_rays_per_point = static_cast<std::size_t>(a.max_rays);
  if (a.bridge >= 0) options.bridge_max_cells = static_cast<std::size_t>(a.bridge);
  if (a.body == 0) options.body_box_m.clear();
  if (a.moving >= 0) options.moving_removal_enabled = a.moving != 0;
  if (a.moving_pass_deg >= 0) options.moving_pass_angle_deg = a.moving_pass_deg;
  if (a.moving_gap_deg >= 0) options.moving_max_gap_deg = a.moving_gap_deg;
  if (a.moving_level >= 0) options.moving_max_level_rays = static_cast<std::size_t>(a.moving_level);
  if (a.moving_rays >= 0) options.moving_min_rays = static_cast<std::size_t>(a.moving_rays);
  return options;
}

edgecarve::SyntheticDriveOptions DriveOptionsFrom(const DriveArgs& a) {
  edgecarve::SyntheticDriveOptions drive_options;
  drive_options.points_per_keyframe = a.points;
  drive_options.keyframe_rate_hz = a.rate_hz;
  drive_options.min_views = a.min_views;
  drive_options.max_views = a.max_views;
  return drive_options;
}

// Reads --input into *recorded and caps the keyframes at its length; false
// (with the reason on stderr) when it cannot be read.
bool ReadRecordedInput(DriveArgs* a, std::vector<edgecarve::MapUpdate>* recorded) {
  if (a->input_path.empty()) return true;
  std::ifstream in(a->input_path);
  if (!in) {
    std::fprintf(stderr, "cannot read %s\n", a->input_path.c_str());
    return false;
  }
  try {
    *recorded = edgecarve::ReadMapInput(in, a->input_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return false;
  }
  a->keyframes = std::min<int>(a->keyframes, static_cast<int>(recorded->size()));
  return true;
}

// Per-update stage times (ms) and the walk's throughput.
struct StageTimes {
  std::vector<double> cpu, total, insert, shrink, trace, grow, retire, moving, extract;
  std::uint64_t traversed = 0;
  std::uint64_t max_outside = 0;  // most live cameras outside O after one update
  double trace_s = 0.0;

  void Add(const edgecarve::CarverStats& s, double cpu_ms, double extract_ms) {
    cpu.push_back(cpu_ms);
    total.push_back(s.total_ns * 1e-6);
    insert.push_back(s.insert_ns * 1e-6);
    shrink.push_back(s.shrink_ns * 1e-6);
    trace.push_back(s.trace_ns * 1e-6);
    grow.push_back(s.grow_ns * 1e-6);
    retire.push_back(s.retire_ns * 1e-6);
    moving.push_back(s.moving_ns * 1e-6);
    extract.push_back(extract_ms);
    max_outside = std::max(max_outside, s.cameras_outside_o);
    traversed += s.cells_traversed;
    trace_s += s.trace_ns * 1e-9;
  }
};

void PrintUpdateLine(int k, const edgecarve::MapUpdate& update, const edgecarve::CarverStats& s,
                     const StageTimes& times) {
  std::printf(
      "update %d points %zu inserted %llu deferred %llu retried %llu into_o %llu out_of_o %llu "
      "cams_outside %llu total %.1f insert %.1f shrink %.1f trace %.1f grow %.1f retire %.1f "
      "extract %.1f ms\n",
      k, update.points.size(), static_cast<unsigned long long>(s.points_inserted),
      static_cast<unsigned long long>(s.points_deferred),
      static_cast<unsigned long long>(s.points_retried),
      static_cast<unsigned long long>(s.cells_added_to_o),
      static_cast<unsigned long long>(s.cells_removed_from_o),
      static_cast<unsigned long long>(s.cameras_outside_o), times.total.back(), times.insert.back(),
      times.shrink.back(), times.trace.back(), times.grow.back(), times.retire.back(),
      times.extract.back());
}

void PrintReportLine(double distance_m, const edgecarve::CarverStats& s,
                     const edgecarve::TriangleMesh& mesh, std::uint64_t sink_triangles) {
  std::printf("%.3f %.1f %.1f %llu %llu %llu %zu %llu %llu\n", distance_m / 1000.0,
              CurrentRssKb() / 1024.0, PeakRssKb() / 1024.0,
              static_cast<unsigned long long>(s.cells), static_cast<unsigned long long>(s.vertices),
              static_cast<unsigned long long>(s.o_cells), mesh.triangles.size(),
              static_cast<unsigned long long>(s.live_rays),
              static_cast<unsigned long long>(sink_triangles));
  std::fflush(stdout);
}

// The final live mesh and the boundary of every free cell (--mesh-out).
void WriteFinalMeshes(const edgecarve::Carver& carver, const std::string& prefix,
                      const edgecarve::PlyMetadata& meta) {
  edgecarve::TriangleMesh live;
  carver.ExtractLiveMesh(&live);
  std::ofstream f(prefix + "-live.ply", std::ios::binary);
  edgecarve::WritePly(live, meta, f);
  edgecarve::TriangleMesh free_mesh;
  carver.ExtractFreeSpaceBoundary(&free_mesh);
  std::ofstream g(prefix + "-free.ply", std::ios::binary);
  edgecarve::WritePly(free_mesh, meta, g);
}

void PrintStageRows(const StageTimes& times) {
  auto row = [](const char* name, const std::vector<double>& v) {
    std::printf("%-8s mean %7.2f ms  p50 %7.2f  p99 %7.2f  max %7.2f\n", name, Mean(v),
                Percentile(v, 0.5), Percentile(v, 0.99), *std::max_element(v.begin(), v.end()));
  };
  row("total", times.total);
  row("cpu", times.cpu);
  row("insert", times.insert);
  row("shrink", times.shrink);
  row("trace", times.trace);
  row("grow", times.grow);
  row("retire", times.retire);
  row("moving", times.moving);
  row("extract", times.extract);
  std::printf("walk throughput %.2f Mcells/s (%llu cells in trace stage %.2f s)\n",
              times.traversed / std::max(times.trace_s, 1e-9) / 1e6,
              static_cast<unsigned long long>(times.traversed), times.trace_s);
}

void PrintTotals(const edgecarve::CarverStats& t, const edgecarve::CarverOptions& options,
                 std::uint64_t max_outside) {
  std::printf(
      "inserted %llu deferred %llu retried %llu rej_cap %llu rej_locked %llu rej_norays %llu "
      "rej_dup %llu rej_outside %llu dropped %llu walk_failures %llu pending %llu\n",
      static_cast<unsigned long long>(t.points_inserted),
      static_cast<unsigned long long>(t.points_deferred),
      static_cast<unsigned long long>(t.points_retried),
      static_cast<unsigned long long>(t.rejected_cap),
      static_cast<unsigned long long>(t.rejected_locked),
      static_cast<unsigned long long>(t.rejected_no_rays),
      static_cast<unsigned long long>(t.rejected_duplicate),
      static_cast<unsigned long long>(t.rejected_outside),
      static_cast<unsigned long long>(t.deferred_dropped),
      static_cast<unsigned long long>(t.walk_failures),
      static_cast<unsigned long long>(t.pending_points));
  std::printf("several-at-once steps %llu tried, %llu kept; cells into O %llu, out of O %llu\n",
              static_cast<unsigned long long>(t.group_attempts),
              static_cast<unsigned long long>(t.group_successes),
              static_cast<unsigned long long>(t.cells_added_to_o),
              static_cast<unsigned long long>(t.cells_removed_from_o));
  std::printf("bridged joins %llu (%llu extra cells)\n",
              static_cast<unsigned long long>(t.bridged_changes),
              static_cast<unsigned long long>(t.bridge_cells));
  std::printf("several-at-once memo: %llu of the tried steps skipped (same outcome)\n",
              static_cast<unsigned long long>(t.group_skipped));
  std::printf(
      "moving points: %s, %llu examined, %llu removed, %llu kept (O not shrinkable); "
      "cameras outside O: at most %llu in an update\n",
      options.moving_removal_enabled ? "on" : "off",
      static_cast<unsigned long long>(t.moving_checked),
      static_cast<unsigned long long>(t.points_removed_moving),
      static_cast<unsigned long long>(t.moving_deferred),
      static_cast<unsigned long long>(max_outside));
  std::printf("rays traced %llu retraced %llu untraced %llu; emitted %llu triangles\n",
              static_cast<unsigned long long>(t.rays_traced),
              static_cast<unsigned long long>(t.rays_retraced),
              static_cast<unsigned long long>(t.rays_untraced),
              static_cast<unsigned long long>(t.triangles_emitted));
}

}  // namespace

int main(int argc, char** argv) {
  DriveArgs args;
  const int stop = ParseArgs(argc, argv, &args);
  if (stop >= 0) return stop;
  const edgecarve::CarverOptions options = CarverOptionsFrom(args);
  CountingSink sink;
  edgecarve::Carver carver(options, &sink);
  edgecarve::SyntheticDrive drive(DriveOptionsFrom(args));
  std::vector<edgecarve::MapUpdate> recorded;
  if (!ReadRecordedInput(&args, &recorded)) return 2;
  edgecarve::PlyMetadata meta;
  if (!args.like_path.empty()) edgecarve::ReadPlyFile(args.like_path, &meta);
  std::ofstream export_file;
  if (!args.export_path.empty()) {
    export_file.open(args.export_path);
    edgecarve::WriteMapInputHeader(export_file);
  }
  std::ofstream removed_file;
  if (!args.removed_path.empty()) {
    removed_file.open(args.removed_path);
    removed_file.precision(17);
    removed_file << "# points removed as moving: update point_id x y z\n";
  }
  StageTimes times;
  std::uint64_t artifacts_sum = 0;
  int artifact_samples = 0;
  const auto every = [](int k, int period) { return period > 0 && k % period == period - 1; };
  std::printf("# km rss_mb peak_mb cells vertices o_cells live_tris live_rays sink_tris\n");
  for (int k = 0; k < args.keyframes; ++k) {
    const edgecarve::MapUpdate update =
        recorded.empty() ? drive.Next() : std::move(recorded[static_cast<std::size_t>(k)]);
    if (export_file.is_open()) edgecarve::WriteMapUpdate(update, export_file);
    const double cpu0 = ThreadCpuMs();
    const edgecarve::CarverStats s = carver.Update(update);
    const double cpu_ms = ThreadCpuMs() - cpu0;
    if (removed_file.is_open()) {
      for (const edgecarve::RemovedPoint& p : carver.RemovedAsMoving()) {
        removed_file << k << ' ' << p.id << ' ' << p.point_in_world.x() << ' '
                     << p.point_in_world.y() << ' ' << p.point_in_world.z() << '\n';
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    edgecarve::TriangleMesh mesh;
    carver.ExtractLiveMesh(&mesh);
    times.Add(
        s, cpu_ms,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (args.per_update != 0) PrintUpdateLine(k, update, s, times);
    if (!args.mesh_out.empty() && every(k, args.mesh_every)) {
      std::ofstream f(args.mesh_out + "-u" + std::to_string(k) + ".ply", std::ios::binary);
      edgecarve::WritePly(mesh, meta, f);
    }
    if (every(k, args.artifacts_every)) {
      artifacts_sum += carver.CountCriticalArtifacts();
      ++artifact_samples;
    }
    if (every(k, args.report_every)) PrintReportLine(drive.distance_m(), s, mesh, sink.triangles);
  }
  if (!args.mesh_out.empty()) WriteFinalMeshes(carver, args.mesh_out, meta);
  if (args.input_path.empty()) {
    std::printf("keyframes %d points/kf %d views %d-%d rate %.1f Hz", args.keyframes, args.points,
                args.min_views, args.max_views, args.rate_hz);
  } else {
    std::printf("input %s: %d updates", args.input_path.c_str(), args.keyframes);
  }
  std::printf(" ich %d threshold %.2f rays/point %zu\n", args.ich, options.free_vote_threshold,
              options.max_rays_per_point);
  PrintStageRows(times);
  PrintTotals(carver.Totals(), options, times.max_outside);
  if (artifact_samples > 0) {
    std::printf("critical artifacts: mean %.2f per sample over %d samples\n",
                static_cast<double>(artifacts_sum) / artifact_samples, artifact_samples);
  }
  std::printf("final artifacts %llu peak rss %.1f MB\n",
              static_cast<unsigned long long>(carver.CountCriticalArtifacts()),
              PeakRssKb() / 1024.0);
  return 0;
}
