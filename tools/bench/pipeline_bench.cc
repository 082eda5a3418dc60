// End-to-end benchmark of the mapping pipeline on one KITTI-layout drive (a
// KITTI raw drive or edgecarve-sim output): the edge-point front-end feeding
// the carving back-end with the daemon's default options and its lossless
// `--rate max` policy (daemon/pipeline.cc), every stage timed in-process,
// since the daemon only exposes front-end / back-end totals. The stages run
// one after the other in one thread, so each time is that stage's own work
// without contention; the daemon runs the back-end on its own thread,
// overlapping the front-end, so its real-time factor lies between the
// sequential one printed here and the overlapped bound (sensor time / the
// larger of front-end and back-end time), depending on the free cores.
//
// Per stage it prints calls, mean / p99 / max ms per call and the mean ms
// per frame (stage total / frames): front-end extraction, tracking (pyramid
// + KLT + filters), estimation; back-end insertion, shrink, trace, grow,
// retire (CarverStats of each Update); extract (Carver::ExtractLiveMesh
// after each keyframe update, what the daemon publishes) and snapshot (the
// binary PLY of retired chunks + live mesh encoded after each keyframe, what
// the daemon's snapshot thread writes, without the disk). Image decoding is
// timed apart and is not pipeline time. Then the real-time factors, the
// points per keyframe, peak RSS, the back-end's critical-artifact count and,
// with --mesh, the final mesh (PLY with the drive's frame and origin) for
// edgecarve-eval.
//
//   edgecarve-benchmark --drive DIR [--detector edge|harris|fast] [--step T_EDGES]
//       [--ich 0|1] [--frames N] [--mesh OUT.ply] [--json] [--no-snapshot]
//       [--threads N] [--max-sigma M]
//
// --max-sigma sets the front-end's position-uncertainty bound
// (frontend.estimation.max_position_sigma_m, m); the installed daemon
// configuration uses 0.45 (config/edgecarved.yaml, docs/FRONTEND.md).
//
// On a shared machine report the load too (`uptime`): wall times grow with it.
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "core/carving/carver.h"
#include "core/common/error.h"
#include "core/common/options.h"
#include "core/common/time.h"
#include "core/frontend/edge_point_frontend.h"
#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"

namespace {

using edgecarve::DurationNs;
using edgecarve::NanosToMillis;

struct Args {
  std::string drive;
  edgecarve::FrontendOptions frontend;
  edgecarve::CarverOptions carver;
  std::size_t max_frames = 0;  // 0 = all
  std::string mesh_out;
  bool json = false;
  bool snapshot = true;
};

int Usage(const std::string& why) {
  std::fprintf(stderr,
               "error: %s\nusage: edgecarve-benchmark --drive DIR [--detector edge|harris|fast] "
               "[--step T_EDGES] [--ich 0|1] [--frames N] [--mesh OUT.ply] [--json] "
               "[--no-snapshot] [--threads N] [--max-sigma M]\n",
               why.c_str());
  return 2;
}

// Empty when parsed; else the usage error.
std::string Parse(int argc, char** argv, Args* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    const bool has_value = i + 1 < argc;
    auto value = [&]() { return std::string(argv[++i]); };
    if (key == "--json") {
      args->json = true;
    } else if (key == "--no-snapshot") {
      args->snapshot = false;
    } else if (key == "--help") {
      return "help";
    } else if (!has_value) {
      return "missing value for " + key + " (or unknown flag)";
    } else if (key == "--drive") {
      args->drive = value();
    } else if (key == "--detector") {
      const std::string v = value();
      if (v == "edge") {
        args->frontend.detector = edgecarve::DetectorKind::kEdgePoints;
      } else if (v == "harris") {
        args->frontend.detector = edgecarve::DetectorKind::kHarris;
      } else if (v == "fast") {
        args->frontend.detector = edgecarve::DetectorKind::kFast;
      } else {
        return "unknown detector " + v;
      }
    } else if (key == "--step") {
      args->frontend.edge_points.chain_step_px = std::stoi(value());
    } else if (key == "--ich") {
      args->carver.inverse_cone_enabled = std::stoi(value()) != 0;
    } else if (key == "--frames") {
      args->max_frames = static_cast<std::size_t>(std::stoul(value()));
    } else if (key == "--mesh") {
      args->mesh_out = value();
    } else if (key == "--threads") {
      args->frontend.num_threads = std::stoi(value());
    } else if (key == "--max-sigma") {
      args->frontend.estimation.max_position_sigma_m = std::stod(value());
    } else {
      return "unknown argument " + key;
    }
  }
  if (args->drive.empty()) return "--drive is required";
  if (std::string r = edgecarve::CheckMessage(args->frontend); !r.empty()) return r;
  if (std::string r = edgecarve::CheckMessage(args->carver); !r.empty()) return r;
  return "";
}

// Durations of one stage, one entry per call, in ms.
struct Stage {
  explicit Stage(const char* stage_name) : name(stage_name) {}
  const char* name;
  std::vector<double> ms;
  double total_ms = 0.0;
  void Add(DurationNs ns) {
    ms.push_back(NanosToMillis(ns));
    total_ms += NanosToMillis(ns);
  }
};

// Linear interpolation between order statistics (as edgecarve-eval).
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void AppendMesh(const edgecarve::TriangleMesh& part, edgecarve::TriangleMesh* all) {
  const auto base = static_cast<std::uint32_t>(all->vertices.size());
  all->vertices.insert(all->vertices.end(), part.vertices.begin(), part.vertices.end());
  for (const auto& t : part.triangles)
    all->triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

int Run(const Args& args) {
  const auto drive = edgecarve::KittiRawDrive::Open(args.drive);
  std::size_t n = drive.NumFrames();
  if (args.max_frames > 0) n = std::min(n, args.max_frames);
  if (n == 0) throw std::runtime_error(args.drive + ": no frames");

  edgecarve::EdgePointFrontend frontend(args.frontend, drive.Intrinsics());
  edgecarve::InMemorySurfaceSink sink;
  edgecarve::Carver carver(args.carver, &sink);
  edgecarve::PlyMetadata metadata;
  metadata.origin = drive.Origin();
  metadata.frame = "enu";

  Stage decode{"decode"}, extraction{"extraction"}, tracking{"tracking"}, estimation{"estimation"},
      frontend_total{"frontend"}, insertion{"insertion"}, shrink{"shrink"}, trace{"trace"},
      grow{"grow"}, retire{"retire"}, backend{"backend"}, extract{"extract"}, snapshot{"snapshot"},
      frame_total{"frame_total"};
  std::uint64_t points_inserted = 0;
  std::size_t updates = 0;
  std::size_t snapshot_bytes = 0;
  edgecarve::TriangleMesh live;

  auto run_backend = [&](const edgecarve::MapUpdate& update) -> DurationNs {
    const edgecarve::CarverStats s = carver.Update(update);
    ++updates;
    points_inserted += s.points_inserted;
    insertion.Add(s.insert_ns);
    shrink.Add(s.shrink_ns);
    trace.Add(s.trace_ns);
    grow.Add(s.grow_ns);
    retire.Add(s.retire_ns);
    backend.Add(s.total_ns);
    // What the daemon does after a keyframe: publish the live mesh, and
    // (every period) snapshot retired chunks + live mesh.
    DurationNs t0 = edgecarve::MonotonicNowNs();
    carver.ExtractLiveMesh(&live);
    const DurationNs extract_ns = edgecarve::MonotonicNowNs() - t0;
    extract.Add(extract_ns);
    DurationNs snapshot_ns = 0;
    if (args.snapshot) {
      t0 = edgecarve::MonotonicNowNs();
      edgecarve::TriangleMesh all;
      for (const auto& chunk : sink.chunks()) AppendMesh(chunk, &all);
      AppendMesh(live, &all);
      snapshot_bytes = edgecarve::EncodePly(all, metadata).size();
      snapshot_ns = edgecarve::MonotonicNowNs() - t0;
      snapshot.Add(snapshot_ns);
    }
    return s.total_ns + extract_ns;  // snapshot runs on its own thread in the daemon
  };

  const double cpu_start = ProcessCpuSeconds();
  double pipeline_wall_ms = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    edgecarve::Frame frame;
    DurationNs t0 = edgecarve::MonotonicNowNs();
    frame.sequence = drive.FileIndex(i);
    frame.time_ns = drive.FrameTime(i);
    frame.image = drive.LoadImage(i);
    decode.Add(edgecarve::MonotonicNowNs() - t0);
    const edgecarve::Rigid3d world_from_camera = drive.WorldFromCamera(i);

    t0 = edgecarve::MonotonicNowNs();
    edgecarve::FrontendResult result = frontend.ProcessFrame(frame, world_from_camera);
    DurationNs frame_ns = edgecarve::MonotonicNowNs() - t0;
    const edgecarve::FrontendTimings& ft = result.timings;
    extraction.Add(ft.extraction_ns);
    tracking.Add(ft.pyramid_ns + ft.tracking_ns + ft.filtering_ns);
    estimation.Add(ft.estimation_ns);
    frontend_total.Add(ft.total_ns);
    if (result.update) frame_ns += run_backend(*result.update);
    frame_total.Add(frame_ns);
    pipeline_wall_ms += NanosToMillis(frame_ns);
  }
  // End of the drive: the remaining tracks, as the daemon's Finish().
  DurationNs t0 = edgecarve::MonotonicNowNs();
  const edgecarve::MapUpdate rest = frontend.Finish();
  const DurationNs finish_frontend_ns = edgecarve::MonotonicNowNs() - t0;
  estimation.total_ms += NanosToMillis(finish_frontend_ns);  // counted per frame, not as a call
  pipeline_wall_ms += NanosToMillis(finish_frontend_ns);
  if (!rest.cameras.empty() || !rest.points.empty()) {
    pipeline_wall_ms += NanosToMillis(run_backend(rest));
  }
  const double cpu_s = ProcessCpuSeconds() - cpu_start;

  t0 = edgecarve::MonotonicNowNs();
  const std::uint64_t artifacts = carver.CountCriticalArtifacts();
  const double artifacts_ms = NanosToMillis(edgecarve::MonotonicNowNs() - t0);
  const std::size_t live_triangles = live.triangles.size();
  edgecarve::TriangleMesh all;
  for (const auto& chunk : sink.chunks()) AppendMesh(chunk, &all);
  AppendMesh(live, &all);
  if (!args.mesh_out.empty()) {
    std::ofstream out(args.mesh_out, std::ios::binary);
    if (!out) throw std::runtime_error(args.mesh_out + ": cannot open for writing");
    edgecarve::WritePly(all, metadata, out);
    out.close();
    if (!out) throw std::runtime_error(args.mesh_out + ": write failed");
  }

  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double peak_rss_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  // As the daemon's summary: first to last frame time.
  const double sensor_s = edgecarve::NanosToSeconds(drive.FrameTime(n - 1) - drive.FrameTime(0));
  const double rtf = pipeline_wall_ms > 0 ? sensor_s / (pipeline_wall_ms / 1000.0) : 0.0;
  // Front-end and back-end overlapped perfectly (the daemon with a free core each).
  const double frontend_ms = frontend_total.total_ms + NanosToMillis(finish_frontend_ns);
  const double backend_ms = backend.total_ms + extract.total_ms;
  const double longer_ms = std::max(frontend_ms, backend_ms);
  const double rtf_overlapped = longer_ms > 0 ? sensor_s / (longer_ms / 1000.0) : 0.0;
  const edgecarve::FrontendStats& fs = frontend.Totals();
  const double keyframes = std::max(1, fs.keyframes);
  const double frames = static_cast<double>(n);

  std::vector<Stage*> stages = {&extraction, &tracking, &estimation,  &frontend_total, &insertion,
                                &shrink,     &trace,    &grow,        &retire,         &backend,
                                &extract,    &snapshot, &frame_total, &decode};
  if (args.json) {
    nlohmann::json j = {{"class", "BENCH"},
                        {"drive", args.drive},
                        {"detector", edgecarve::ToString(args.frontend.detector)},
                        {"step_px", args.frontend.edge_points.chain_step_px},
                        {"ich", args.carver.inverse_cone_enabled},
                        {"frames", n},
                        {"keyframes", fs.keyframes},
                        {"updates", updates},
                        {"sensor_s", sensor_s},
                        {"pipeline_wall_s", pipeline_wall_ms / 1000.0},
                        {"process_cpu_s", cpu_s},
                        {"realtime_factor", rtf},
                        {"realtime_factor_overlapped", rtf_overlapped},
                        {"extracted_per_keyframe", fs.extracted / keyframes},
                        {"accepted_per_keyframe", fs.accepted / keyframes},
                        {"inserted_per_keyframe", static_cast<double>(points_inserted) / keyframes},
                        {"points_accepted", fs.accepted},
                        {"points_inserted", points_inserted},
                        {"triangles", all.triangles.size()},
                        {"live_triangles", live_triangles},
                        {"retired_chunks", sink.chunks().size()},
                        {"snapshot_bytes", snapshot_bytes},
                        {"critical_artifacts", artifacts},
                        {"critical_artifacts_ms", artifacts_ms},
                        {"peak_rss_mb", peak_rss_mb},
                        {"mesh", args.mesh_out}};
    nlohmann::json st = nlohmann::json::object();
    for (const Stage* s : stages) {
      st[s->name] = {{"calls", s->ms.size()},
                     {"mean_ms", s->ms.empty() ? 0.0 : s->total_ms / double(s->ms.size())},
                     {"p99_ms", Quantile(s->ms, 0.99)},
                     {"max_ms", Quantile(s->ms, 1.0)},
                     {"per_frame_ms", s->total_ms / frames}};
    }
    j["stages"] = st;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  std::printf("drive %s\n", args.drive.c_str());
  std::printf(
      "%zu frames %dx%d, %d keyframes, %zu back-end updates; detector %s, T_edges %d, ICH %s\n", n,
      drive.Intrinsics().width, drive.Intrinsics().height, fs.keyframes, updates,
      edgecarve::ToString(args.frontend.detector), args.frontend.edge_points.chain_step_px,
      args.carver.inverse_cone_enabled ? "on" : "off");
  std::printf("%-12s %6s %10s %10s %10s %12s\n", "stage", "calls", "mean ms", "p99 ms", "max ms",
              "ms/frame");
  for (const Stage* s : stages) {
    std::printf("%-12s %6zu %10.2f %10.2f %10.2f %12.2f\n", s->name, s->ms.size(),
                s->ms.empty() ? 0.0 : s->total_ms / double(s->ms.size()), Quantile(s->ms, 0.99),
                Quantile(s->ms, 1.0), s->total_ms / frames);
  }
  std::printf(
      "(tracking = pyramid + KLT + filters; frontend and backend are the totals of their stages; "
      "frame_total = front-end + back-end + extract; snapshot is the daemon's snapshot thread's "
      "encoding, decode is PNG decoding, neither in frame_total; Finish's estimation is in "
      "ms/frame only)\n");
  std::printf(
      "real-time factor %.2fx sequential, %.2fx with front-end and back-end overlapped (%.2f s of "
      "sensor data, pipeline wall %.2f s: front-end %.2f s, back-end + extract %.2f s; process "
      "CPU %.2f s)\n",
      rtf, rtf_overlapped, sensor_s, pipeline_wall_ms / 1000.0, frontend_ms / 1000.0,
      backend_ms / 1000.0, cpu_s);
  std::printf(
      "points per keyframe: extracted %.0f, reconstructed (accepted) %.0f, inserted by the "
      "back-end %.0f\n",
      fs.extracted / keyframes, fs.accepted / keyframes,
      static_cast<double>(points_inserted) / keyframes);
  std::printf("mesh %zu triangles (%zu live, %zu retired chunks), snapshot %zu bytes\n",
              all.triangles.size(), live_triangles, sink.chunks().size(), snapshot_bytes);
  std::printf("critical artifacts (back-end count) %llu (%.1f ms)\n",
              static_cast<unsigned long long>(artifacts), artifacts_ms);
  std::printf("peak RSS %.1f MB\n", peak_rss_mb);
  if (!args.mesh_out.empty()) std::printf("mesh written to %s\n", args.mesh_out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  try {
    if (const std::string why = Parse(argc, argv, &args); !why.empty()) return Usage(why);
  } catch (const std::exception& e) {  // std::stoi on a bad number
    return Usage(std::string("bad value: ") + e.what());
  }
  try {
    return Run(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
