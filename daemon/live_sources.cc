#include "daemon/live_sources.h"

#include <algorithm>
#include <cstdio>

#include "core/common/error.h"
#include "core/common/log.h"
#include "drivers/fusion/log_replay.h"
#include "drivers/gnss/gnss_pose_source.h"

namespace edgecarve {
namespace {

GeoOrigin OriginOf(const LiveGnssOptions& gnss) {
  if (gnss.origin.size() != 3) return GeoOrigin{};
  return GeoOrigin{gnss.origin[0], gnss.origin[1], gnss.origin[2], true};
}

// The registered backend `driver` names (nullptr for "none"); Check() has
// already refused names that are not registered.
template <typename B>
const B* Selected(const std::string& driver, const std::vector<B>& backends) {
  for (const B& b : backends) {
    if (b.info.name == driver) return &b;
  }
  return nullptr;
}

// The names of a kind's backends, for messages.
template <typename B>
std::string Names(const std::vector<B>& backends) {
  std::string names;
  for (const B& b : backends) names += (names.empty() ? "" : ", ") + b.info.name;
  return names.empty() ? "none in this build" : names;
}

// The shift that puts every log record on the daemon clock (LogReplayOptions).
DurationNs LogShift(const SourceOptions& o, const GnssBackend* gnss, const CanBackend* can) {
  TimestampNs log_start = o.log_replay.log_start_ns;
  if (log_start == 0) {
    std::optional<TimestampNs> first;
    auto earliest = [&first](std::optional<TimestampNs> t) {
      if (t && (!first || *t < *first)) first = t;
    };
    if (gnss != nullptr && gnss->first_record_time) {
      earliest(gnss->first_record_time(*o.gnss.backends.Find(o.gnss.driver)));
    }
    if (can != nullptr && can->first_record_time) {
      earliest(can->first_record_time(*o.can.backends.Find(o.can.driver)));
    }
    if (!first) return 0;  // empty logs: nothing to shift
    log_start = *first;
  }
  const TimestampNs anchor =
      o.log_replay.anchor_realtime_ns > 0 ? o.log_replay.anchor_realtime_ns : RealtimeNowNs();
  return anchor - log_start;
}

std::unique_ptr<GnssFixStream> MakeGnss(const LiveGnssOptions& gnss, const GnssBackend* backend,
                                        LogReplayTiming timing, const RawInputTaps& taps) {
  if (backend == nullptr) return nullptr;
  auto stream = backend->open(*gnss.backends.Find(gnss.driver), timing);
  if (taps.gnss) {
    stream->SetLineTap([tap = taps.gnss](const std::string& line) { tap(line + "\n"); });
  }
  return stream;
}

std::unique_ptr<PoseSource> GnssOnly(const LiveGnssOptions& gnss, const GnssBackend* backend,
                                     LogReplayTiming timing, const RawInputTaps& taps) {
  GnssPoseOptions pose_options;
  pose_options.origin = OriginOf(gnss);
  pose_options.min_speed_for_course_mps = gnss.min_speed_for_course_mps;
  return std::make_unique<GnssPoseSource>(MakeGnss(gnss, backend, timing, taps), pose_options);
}

// A CAN input whose frames also go to a tap as candump -l lines. The
// interface is written as "can0": the log replay reads every interface by
// default, and the frames of one recording come from one input.
class TappedCanInput final : public CanFrameInput {
 public:
  TappedCanInput(std::unique_ptr<CanFrameInput> inner, std::function<void(std::string)> tap)
      : inner_(std::move(inner)), tap_(std::move(tap)) {}
  std::string Name() const override { return inner_->Name(); }
  std::string Open() override { return inner_->Open(); }
  void Close() override { inner_->Close(); }
  ReadStatus Next(CanFrame* frame, DurationNs timeout_ns) override {
    const ReadStatus status = inner_->Next(frame, timeout_ns);
    if (status == ReadStatus::kOk) {
      char time[48];
      std::snprintf(time, sizeof time, "(%lld.%06lld) can0 ",
                    static_cast<long long>(frame->time_ns / kNanosPerSecond),
                    static_cast<long long>(frame->time_ns % kNanosPerSecond / 1000));
      tap_(time + FormatCanFrame(*frame) + "\n");
    }
    return status;
  }
  int PollFd() const override { return inner_->PollFd(); }
  std::uint64_t BadInput() const override { return inner_->BadInput(); }

 private:
  std::unique_ptr<CanFrameInput> inner_;
  std::function<void(std::string)> tap_;
};

}  // namespace

LiveSources OpenLiveSources(const SourceOptions& options, const RawInputTaps& taps) {
  const BackendRegistry& registry = BuiltInBackends();
  LiveSources live;
  const LiveCameraOptions& camera = options.camera;
  const CameraBackend* camera_backend = Selected(camera.driver, registry.Cameras());
  if (camera_backend == nullptr) {
    throw InputError("sources",
                     "no camera source: give --replay PATH, sources.replay.path or "
                     "sources.camera.driver (" +
                         Names(registry.Cameras()) + ")");
  }
  live.camera = camera_backend->open(*camera.backends.Find(camera.driver));
  const LiveGnssOptions& gnss = options.gnss;
  const LiveCanOptions& can = options.can;
  const GnssBackend* gnss_backend = Selected(gnss.driver, registry.Gnss());
  const CanBackend* can_backend = Selected(can.driver, registry.Can());
  if (gnss_backend == nullptr && can_backend == nullptr) {
    throw InputError("sources", "no pose source: set sources.gnss.driver (" +
                                    Names(registry.Gnss()) + ") and/or sources.can.driver (" +
                                    Names(registry.Can()) + ")");
  }
  live.log_inputs = (gnss_backend != nullptr && gnss_backend->first_record_time) ||
                    (can_backend != nullptr && can_backend->first_record_time);
  LogReplayTiming timing;
  timing.pace = options.log_replay.pace;
  if (live.log_inputs) {
    timing.shift_ns = LogShift(options, gnss_backend, can_backend);
    live.log_shift_ns = timing.shift_ns;
    live.log_paced = timing.pace;
    char shift[64];
    std::snprintf(shift, sizeof shift, "%.3f", NanosToSeconds(timing.shift_ns));
    EC_LOG(kInfo, "sources") << "log inputs on the daemon clock: record times + " << shift << " s"
                             << (timing.pace ? ", paced" : ", unpaced");
  }

  if (can_backend != nullptr) {
    FusedPoseOptions fused;
    fused.fusion = options.fusion;
    fused.fusion.origin = OriginOf(gnss);
    fused.can = can.odometry;
    fused.lenient_dbc = can.lenient_dbc;
    try {
      std::unique_ptr<CanFrameInput> can_input =
          can_backend->open(*can.backends.Find(can.driver), timing);
      if (taps.can) {
        can_input = std::make_unique<TappedCanInput>(std::move(can_input), taps.can);
      }
      auto source = std::make_unique<FusedPoseSource>(MakeGnss(gnss, gnss_backend, timing, taps),
                                                      std::move(can_input), fused);
      live.fused = source.get();
      live.poses = std::move(source);
    } catch (const InputError& e) {
      if (gnss_backend == nullptr) throw;
      live.can_disabled = e.what();
      EC_LOG(kError, "sources") << "CAN odometry disabled: " << e.what()
                                << "; poses from GNSS alone";
    }
  }
  if (!live.poses) live.poses = GnssOnly(gnss, gnss_backend, timing, taps);
  live.camera_view = live.camera.get();
  live.poses_view = live.poses.get();
  EC_LOG(kInfo, "sources") << "live camera " << live.camera->Name() << ", poses "
                           << live.poses->Name();
  return live;
}

nlohmann::json LiveSourceDetails(const LiveSources& live) {
  nlohmann::json j = nlohmann::json::object();
  if (live.camera_view != nullptr) {
    const SourceCounters& c = live.camera_view->Counters();
    nlohmann::json cam = {{"name", live.camera_view->Name()},
                          {"delivered", c.delivered.load()},
                          {"bad_input", c.bad_input.load()},
                          {"device_errors", c.device_errors.load()},
                          {"reconnects", c.reconnects.load()}};
    for (const auto& [name, value] : live.camera_view->DriverCounters()) cam[name] = value;
    j["camera"] = std::move(cam);
  }
  if (live.poses_view != nullptr) {
    const SourceCounters& c = live.poses_view->Counters();
    j["poses"] = {{"name", live.poses_view->Name()},         {"fused", live.fused != nullptr},
                  {"delivered", c.delivered.load()},         {"bad_input", c.bad_input.load()},
                  {"device_errors", c.device_errors.load()}, {"reconnects", c.reconnects.load()}};
  }
  if (live.fused != nullptr) {
    const FusedPoseStats& s = live.fused->Stats();
    if (live.fused->HasGnss()) {
      nlohmann::json& json = j["gnss"];
      const FusedPoseStats::Gnss& from = s.gnss;
      EDGECARVE_FUSED_GNSS_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
    }
    nlohmann::json dbc_errors = nlohmann::json::array();
    for (const std::string& e : live.fused->DbcErrors()) {
      if (dbc_errors.size() < 8) dbc_errors.push_back(e);
    }
    {
      nlohmann::json& json = j["can"];
      const FusedPoseStats::Can& from = s.can;
      EDGECARVE_FUSED_CAN_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
      json["dbc_errors"] = live.fused->DbcErrors().size();
      json["dbc_error_lines"] = dbc_errors;
    }
    {
      nlohmann::json& json = j["fusion"];
      const FusedPoseStats::Fusion& from = s.fusion;
      EDGECARVE_FUSED_FUSION_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
    }
  } else if (live.poses_view != nullptr) {
    j["gnss"] = {{"bad_input", live.poses_view->Counters().bad_input.load()}};
  }
  if (!live.can_disabled.empty()) j["can"] = {{"disabled", live.can_disabled}};
  if (live.log_inputs) {
    j["log_replay"] = {{"shift_ns", live.log_shift_ns}, {"paced", live.log_paced}};
  }
  return j;
}

}  // namespace edgecarve
