#include "daemon/daemon.h"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cmath>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/mesh/ply.h"
#include "daemon/config.h"
#include "daemon/daemon_impl.h"
#include "daemon/pipeline.h"
#include "daemon/state/atomic_file.h"

namespace edgecarve {
namespace {

constexpr int kMainTickMs = 50;  // main loop cadence (watchdog, progress, --once)

LogLevel ToLogLevel(ConfigLogLevel level) {
  switch (level) {
    case ConfigLogLevel::kDebug:
      return LogLevel::kDebug;
    case ConfigLogLevel::kInfo:
      return LogLevel::kInfo;
    case ConfigLogLevel::kWarning:
      return LogLevel::kWarning;
    case ConfigLogLevel::kError:
      return LogLevel::kError;
  }
  return LogLevel::kInfo;
}

Rigid3d ExtrinsicFromOptions(const ExtrinsicOptions& o) {
  constexpr double kDegToRad = M_PI / 180.0;
  Rigid3d t = Rigid3d::Identity();
  t.linear() = RotationFromRollPitchYaw(o.rpy_deg[0] * kDegToRad, o.rpy_deg[1] * kDegToRad,
                                        o.rpy_deg[2] * kDegToRad);
  t.translation() = Eigen::Vector3d(o.translation_m[0], o.translation_m[1], o.translation_m[2]);
  return t;
}

}  // namespace

DaemonImpl::DaemonImpl(const DaemonOptions& options, const DaemonRunOptions& run)
    : options_(options), run_(run), start_ns_(MonotonicNowNs()) {}

DaemonImpl::~DaemonImpl() {
  if (signal_fd_ >= 0) close(signal_fd_);
}

std::shared_ptr<const MapView> DaemonImpl::View() const { return core_->View(); }

std::uint64_t DaemonImpl::SnapshotSequence() const {
  const SnapshotStats stats = snapshots_->Stats();
  return stats.last ? stats.last->sequence : 0;
}

void DaemonImpl::RequestSnapshot() {
  core_->RequestView();
  snapshots_->Request();
}

void DaemonImpl::Setup() {
  SetLogThreshold(ToLogLevel(options_.log.level));
  {
    const std::string effective = EffectiveConfigYaml(options_);
    EC_LOG(kInfo, "config") << "effective configuration"
                            << (run_.config_path.empty() ? "" : " (" + run_.config_path + ")")
                            << ":";
    std::size_t start = 0;
    while (start < effective.size()) {
      const std::size_t end = effective.find('\n', start);
      EC_LOG(kInfo, "config") << "  " << effective.substr(start, end - start);
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  // Sources: a recorded drive (replay), else the live camera and GNSS.
  const DriveBackend* drive = options_.sources.SelectedDrive();
  const bool live = drive == nullptr;
  bool lossless = false;
  Rigid3d vehicle_from_camera = ExtrinsicFromOptions(options_.sources.vehicle_from_camera);
  GeoOrigin origin;
  std::string frame_convention = "enu";
  std::optional<PinholeIntrinsics> intrinsics;
  const std::filesystem::path state_dir = options_.state_dir;
  const bool resume = options_.map.resume == ResumeMode::kAlways ||
                      (options_.map.resume == ResumeMode::kAuto && live);
  if (live) {
    // The map's frame comes first: a resumed map keeps its persisted origin
    // and the live poses are anchored at it.
    MapInfo wanted;
    const auto& configured = options_.sources.gnss.origin;
    if (configured.size() == 3) {
      wanted.origin = GeoOrigin{configured[0], configured[1], configured[2], true};
    }
    storage_ =
        MapStorage::Open(state_dir, options_.map, wanted, resume, /*adopt_origin=*/true, "live");
    const GeoOrigin kept = storage_->Map().origin;
    if (kept.valid) {
      options_.sources.gnss.origin = {kept.latitude_deg, kept.longitude_deg, kept.altitude_m};
    } else if (wanted.origin.valid) {
      storage_->SetOrigin(wanted.origin);  // a resumed map created without one takes it
    }
    OpenLiveSources();
    if (options_.sources.vehicle_from_camera.from_source) {
      throw InputError("sources.vehicle_from_camera",
                       "live sources need from_source: false with translation_m and rpy_deg");
    }
    // Without a configured or persisted origin the world is anchored at the
    // first fix; the core takes it from the pose source and persists it.
    const auto& o = options_.sources.gnss.origin;
    if (o.size() == 3) origin = GeoOrigin{o[0], o[1], o[2], true};
    intrinsics = options_.sources.camera.Intrinsics();
    source_label_ = camera_->Name();
  } else {
    DriveSources sources = drive->open(*options_.sources.drives.Find(drive->info.name));
    frames_total_ = sources.frames_total;
    EC_LOG(kInfo, drive->info.name.c_str())
        << "replaying " << sources.description << ", rate " << sources.rate;
    camera_ = std::move(sources.camera);
    pose_sources_ = std::move(sources.poses);
    if (options_.sources.vehicle_from_camera.from_source && sources.vehicle_from_camera) {
      vehicle_from_camera = *sources.vehicle_from_camera;
    }
    origin = sources.origin;
    frame_convention = sources.frame_convention;
    intrinsics = sources.intrinsics;
    source_label_ = sources.label;
    drive_label_ = sources.label;
    drive_rate_ = sources.rate;
    drive_origin_ = sources.origin;
    drive_frame_ = sources.frame_convention;
    lossless = sources.lossless;
    keep_points_ = sources.keep_points;
    MapInfo wanted;
    wanted.origin = origin;
    wanted.frame = frame_convention;
    storage_ = MapStorage::Open(state_dir, options_.map, wanted, resume, /*adopt_origin=*/false,
                                source_label_);
  }
  for (auto step : {&CameraSource::Open, &CameraSource::Configure, &CameraSource::Start}) {
    const std::string error = ((*camera_).*step)();
    if (!error.empty()) throw InputError(camera_->Name(), error);
  }
  for (auto& source : pose_sources_) {
    const std::string error = source->Start();
    if (!error.empty()) throw InputError(source->Name(), error);
  }
  if (camera_->Intrinsics()) intrinsics = camera_->Intrinsics();

  // Queues and the core.
  frame_queue_ = std::make_unique<FrameQueue>(options_.sources.frame_queue,
                                              options_.sources.max_frame_lag, lossless);
  CoreInputs inputs;
  inputs.frames = frame_queue_.get();
  for (std::size_t i = 0; i < pose_sources_.size(); ++i) {
    pose_queues_.push_back(std::make_unique<PoseQueue>(options_.sources.pose_queue, lossless));
    inputs.poses.push_back(pose_queues_.back().get());
  }
  inputs.vehicle_from_camera = vehicle_from_camera;
  inputs.origin = origin;
  if (live && !origin.valid) inputs.origin_source = pose_sources_.front().get();
  inputs.frame_convention = frame_convention;
  inputs.lossless = lossless;
  if (!options_.record.dir.empty()) {
    RecordingHeader header;
    header.intrinsics = *intrinsics;
    header.vehicle_from_camera = vehicle_from_camera;
    header.origin = origin;
    header.frame_convention = frame_convention;
    header.source = source_label_;
    OpenRecorder(header);
    inputs.recorder = recorder_.get();
  }

  chunks_ = std::make_unique<ChunkStore>(storage_.get());
  sink_ = std::make_unique<ChunkStoreSink>(chunks_.get());
  auto pipeline = std::make_unique<EdgecarvePipeline>(
      options_.frontend, options_.carving, *intrinsics, sink_.get(), inputs.budget_policy);
  pipeline->KeepAcceptedPoints(keep_points_);
  if (std::optional<MapUpdate> carried = storage_->TakeCarriedInput()) {
    EC_LOG(kInfo, "core") << "carrying on the live surface of run " << storage_->Carries()->run
                          << ": " << carried->points.size() << " points, "
                          << carried->cameras.size() << " cameras";
    pipeline->CarryOn(std::move(*carried));
    carried_on_ = true;
  }
  pipeline_ = pipeline.get();
  builder_ = std::move(pipeline);
  core_ = std::make_unique<CoreLoop>(options_, std::move(inputs), builder_.get(), chunks_.get());
  snapshots_ = std::make_unique<SnapshotWriter>(state_dir, options_.snapshots, chunks_.get(),
                                                [this] { return core_->View(); });
  if (options_.server.enabled) {
    server_ = std::make_unique<Server>(options_.server, this);
    server_->Open();
    EC_LOG(kInfo, "server") << (server_->Activated() ? "serving the socket passed by systemd"
                                                     : "serving " + options_.server.socket_path);
    snapshots_->SetListener([this](const SnapshotEvent& e) {
      server_->Broadcast({{"class", "SNAPSHOT"},
                          {"sequence", e.sequence},
                          {"path", e.path.string()},
                          {"time_ns", e.time_ns},
                          {"frames", e.frames},
                          {"vertices", e.vertices},
                          {"triangles", e.triangles},
                          {"bytes", e.bytes},
                          {"duration_ms", NanosToMillis(e.duration_ns)}});
    });
  }
}

void DaemonImpl::OpenRecorder(const RecordingHeader& header) {
  const std::filesystem::path dir = FreshRecordingDir(options_.record.dir);
  if (dir != std::filesystem::path(options_.record.dir)) {
    EC_LOG(kInfo, "record") << options_.record.dir << " already holds a recording; recording into "
                            << dir.string();
  }
  // The configuration replays as it is: without the recording, and with the
  // recording as its drive.
  DaemonOptions replay = options_;
  replay.record.dir.clear();
  const std::string yaml = EffectiveConfigYaml(replay);
  auto writer =
      std::make_unique<RecordingWriter>(dir, header, yaml, options_.record.png_compression);
  const std::uint64_t at_start = writer->BytesAtStart();
  recorder_ =
      std::make_unique<Recorder>(options_.record, std::move(writer), at_start, dir.string());
  EC_LOG(kInfo, "record") << "recording the processed frames into " << dir.string()
                          << " (max_bytes " << options_.record.max_bytes << ", queue "
                          << options_.record.queue_frames << " frames)";
}

void DaemonImpl::OpenLiveSources() {
  // The raw inputs go to the recorder, which exists before the pose thread
  // reads anything (Setup creates it, Run starts the threads).
  RawInputTaps taps;
  if (!options_.record.dir.empty()) {
    taps.can = [this](std::string line) {
      if (recorder_) recorder_->OfferLine(RawLog::kCan, std::move(line));
    };
    taps.gnss = [this](std::string line) {
      if (recorder_) recorder_->OfferLine(RawLog::kGnss, std::move(line));
    };
  }
  live_ = std::make_unique<LiveSources>(edgecarve::OpenLiveSources(options_.sources, taps));
  camera_ = std::move(live_->camera);
  pose_sources_.push_back(std::move(live_->poses));
}

int DaemonImpl::Run() {
  // Block the handled signals before any thread exists, so that every thread
  // inherits the mask and only the signalfd sees them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  sigaddset(&signals, SIGPIPE);
  // A file size limit (RLIMIT_FSIZE, systemd's LimitFSIZE=) must make a
  // snapshot write fail with EFBIG, not kill the daemon with SIGXFSZ.
  sigaddset(&signals, SIGXFSZ);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal_fd_ = signalfd(-1, &signals, SFD_CLOEXEC | SFD_NONBLOCK);
  tty_ = isatty(STDERR_FILENO) == 1;
  try {
    Setup();
  } catch (const std::exception& e) {
    EC_LOG(kError, "edgecarved") << e.what();
    notifier_.Stopping(std::string("failed: ") + e.what());
    return 1;
  }
  const auto timeout = static_cast<DurationNs>(options_.sources.read_timeout_ms * kNanosPerMilli);
  camera_thread_ = std::make_unique<CameraThread>(camera_.get(), frame_queue_.get(), timeout);
  for (std::size_t i = 0; i < pose_sources_.size(); ++i) {
    pose_threads_.push_back(
        std::make_unique<PoseThread>(pose_sources_[i].get(), pose_queues_[i].get(), timeout));
  }
  if (recorder_) recorder_->Start();
  core_->Start();
  snapshots_->Start();
  // The surface carried on is named by this run's first snapshot as soon as
  // it is carved again (the writer waits while the view is carrying on):
  // until then the earlier run's snapshot holds it (docs/DAEMON.md).
  if (carried_on_) snapshots_->Request();
  if (server_) server_->Start();
  for (auto& t : pose_threads_) t->Start();
  camera_thread_->Start();
  state_ = "running";
  notifier_.Ready("mapping " + source_label_);
  MainLoop();
  Shutdown();
  return 0;
}

void DaemonImpl::MainLoop() {
  while (true) {
    pollfd fd{signal_fd_, POLLIN, 0};
    poll(&fd, 1, kMainTickMs);
    signalfd_siginfo info{};
    bool stop = false;
    while (read(signal_fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      if (info.ssi_signo == SIGTERM || info.ssi_signo == SIGINT) {
        EC_LOG(kInfo, "edgecarved") << "signal " << info.ssi_signo << ": stopping";
        stop = true;
      } else if (info.ssi_signo == SIGHUP) {
        Reload();
      }
    }
    const TimestampNs now = MonotonicNowNs();
    // The core thread ends with the replay; a finished core cannot stall and
    // the daemon keeps serving the map, so the pings must go on (the clock
    // stands in for the heartbeat that no longer moves).
    const bool core_done = core_->Counters().finished.load();
    notifier_.Tick(core_done ? static_cast<std::uint64_t>(now) : core_->Counters().heartbeat.load(),
                   now);
    if (now - last_status_ns_ > kNanosPerSecond) {
      notifier_.Status(StatusLine());
      last_status_ns_ = now;
    }
    Progress(false);
    if (stop) return;
    if (core_->Counters().finished.load()) {
      if (state_.load() == std::string("running")) {
        state_ = "finished";
        EC_LOG(kInfo, "edgecarved") << "replay finished";
        snapshots_->Request();
      }
      if (run_.once) return;
    }
  }
}

void DaemonImpl::Shutdown() {
  state_ = "stopping";
  notifier_.Stopping("stopping: final snapshot");
  const TimestampNs start = MonotonicNowNs();
  camera_thread_->RequestStop();
  for (auto& t : pose_threads_) t->RequestStop();
  core_->RequestStop();
  core_->Join();
  if (recorder_) recorder_->Finish();  // what the core queued is written
  camera_thread_->Join();
  for (auto& t : pose_threads_) t->Join();
  WriteAcceptedPoints();
  std::optional<SnapshotEvent> final_snapshot;
  if (options_.snapshots.final_snapshot) {
    final_snapshot = snapshots_->WriteNow();
  } else {
    snapshots_->Stop();
  }
  if (server_) server_->Stop();
  Progress(true);
  EC_LOG(kInfo, "edgecarved") << "stopped in " << NanosToMillis(MonotonicNowNs() - start) << " ms";
  PrintSummary(final_snapshot);
}

void DaemonImpl::WriteAcceptedPoints() {
  if (pipeline_ == nullptr || !keep_points_) return;
  const std::filesystem::path path = std::filesystem::path(options_.state_dir) / "points.ply";
  PlyMetadata metadata;
  metadata.origin = drive_origin_;
  metadata.frame = drive_frame_;
  metadata.extra_comments.push_back("edgecarve front-end points, vertices only");
  try {
    WriteFileAtomically(path, [&](std::ostream& out) {
      WritePlyPointCloud(pipeline_->AcceptedPoints(), metadata, out);
    });
    EC_LOG(kInfo, "edgecarved") << "wrote " << pipeline_->AcceptedPoints().points.size()
                                << " front-end points to " << path.string();
  } catch (const std::exception& e) {
    EC_LOG(kError, "edgecarved") << "cannot write " << path.string() << ": " << e.what();
  }
}

void DaemonImpl::Reload() {
  if (run_.config_path.empty()) {
    EC_LOG(kInfo, "config") << "SIGHUP: no configuration file to reload";
    return;
  }
  try {
    DaemonOptions fresh = LoadConfigFile(run_.config_path);
    // Command-line overrides are not in the file; keep them.
    fresh.state_dir = options_.state_dir;
    fresh.server.socket_path = options_.server.socket_path;
    fresh.sources.drives = options_.sources.drives;
    options_.log = fresh.log;
    SetLogThreshold(ToLogLevel(options_.log.level));
    DaemonOptions compare = fresh;
    compare.log = options_.log;
    if (EffectiveConfigYaml(compare) != EffectiveConfigYaml(options_)) {
      EC_LOG(kWarning, "config") << "SIGHUP: applied log settings; other changes need a restart";
    } else {
      EC_LOG(kInfo, "config") << "SIGHUP: configuration reloaded";
    }
  } catch (const InputError& e) {
    EC_LOG(kError, "config") << "SIGHUP: keeping the running configuration: " << e.what();
  }
}

int RunDaemon(const DaemonOptions& options, const DaemonRunOptions& run) {
  int status = 0;
  TimestampNs released = 0;
  {
    DaemonImpl daemon(options, run);
    status = daemon.Run();
    released = MonotonicNowNs();
  }
  EC_LOG(kDebug, "edgecarved") << "released the map in "
                               << NanosToMillis(MonotonicNowNs() - released) << " ms";
  return status;
}

}  // namespace edgecarve
