#include "daemon/live_sources.h"

#include <algorithm>
#include <cstdio>

#include "core/common/error.h"
#include "core/common/log.h"
#include "drivers/aravis/aravis_camera.h"
#include "drivers/fusion/log_replay.h"
#include "drivers/gnss/gnss_pose_source.h"
#include "drivers/v4l2/v4l2_camera.h"

namespace edgecarve {
namespace {

GeoOrigin OriginOf(const LiveGnssOptions& gnss) {
  if (gnss.origin.size() != 3) return GeoOrigin{};
  return GeoOrigin{gnss.origin[0], gnss.origin[1], gnss.origin[2], true};
}

NmeaSerialOptions NmeaLogOptions(const LiveGnssOptions& gnss) {
  NmeaSerialOptions o = gnss.nmea;  // sentence options (checksums, dates) as for a serial port
  o.device = gnss.nmea_log.path;
  return o;
}

// The shift that puts every log record on the daemon clock (LogReplayOptions).
DurationNs LogShift(const SourceOptions& o) {
  TimestampNs log_start = o.log_replay.log_start_ns;
  if (log_start == 0) {
    std::optional<TimestampNs> first;
    auto earliest = [&first](std::optional<TimestampNs> t) {
      if (t && (!first || *t < *first)) first = t;
    };
    if (o.gnss.driver == GnssDriver::kNmeaLog) earliest(FirstNmeaFixTime(NmeaLogOptions(o.gnss)));
    if (o.can.driver == CanDriver::kCandumpLog) {
      earliest(FirstCandumpTime(o.can.candump_log.path, o.can.candump_log.interface));
    }
    if (!first) return 0;  // empty logs: nothing to shift
    log_start = *first;
  }
  const TimestampNs anchor =
      o.log_replay.anchor_realtime_ns > 0 ? o.log_replay.anchor_realtime_ns : RealtimeNowNs();
  return anchor - log_start;
}

std::unique_ptr<GnssFixStream> MakeGnss(const LiveGnssOptions& gnss, LogReplayTiming timing) {
  switch (gnss.driver) {
    case GnssDriver::kGpsd:
      return std::make_unique<GpsdStream>(gnss.gpsd);
    case GnssDriver::kNmea:
      return std::make_unique<NmeaSerialStream>(gnss.nmea);
    case GnssDriver::kNmeaLog:
      return std::make_unique<ReplayedNmeaLogStream>(NmeaLogOptions(gnss), timing);
    case GnssDriver::kNone:
      break;
  }
  return nullptr;
}

std::unique_ptr<CanFrameInput> MakeCan(const LiveCanOptions& can, LogReplayTiming timing) {
  if (can.driver == CanDriver::kSocketcan) {
    return std::make_unique<CanRawInput>(can.socketcan.interface);
  }
  return std::make_unique<ReplayedCandumpInput>(can.candump_log.path, can.candump_log.interface,
                                                timing);
}

std::unique_ptr<PoseSource> GnssOnly(const LiveGnssOptions& gnss, LogReplayTiming timing) {
  GnssPoseOptions pose_options;
  pose_options.origin = OriginOf(gnss);
  pose_options.min_speed_for_course_mps = gnss.min_speed_for_course_mps;
  return std::make_unique<GnssPoseSource>(MakeGnss(gnss, timing), pose_options);
}

}  // namespace

LiveSources OpenLiveSources(const SourceOptions& options) {
  LiveSources live;
  const LiveCameraOptions& camera = options.camera;
  if (camera.driver == CameraDriver::kV4l2) {
    live.camera = std::make_unique<V4l2Camera>(camera.v4l2);
  } else if (camera.driver == CameraDriver::kAravis) {
    live.camera = std::make_unique<AravisCamera>(camera.aravis);
  } else {
    throw InputError("sources",
                     "no camera source: give --replay PATH, sources.replay.path or "
                     "sources.camera.driver (v4l2 or aravis)");
  }
  const LiveGnssOptions& gnss = options.gnss;
  const LiveCanOptions& can = options.can;
  if (gnss.driver == GnssDriver::kNone && can.driver == CanDriver::kNone) {
    throw InputError("sources",
                     "no pose source: set sources.gnss.driver (gpsd, nmea or nmea_log) and/or "
                     "sources.can.driver (socketcan or candump_log)");
  }
  live.log_inputs = gnss.driver == GnssDriver::kNmeaLog || can.driver == CanDriver::kCandumpLog;
  LogReplayTiming timing;
  timing.pace = options.log_replay.pace;
  if (live.log_inputs) {
    timing.shift_ns = LogShift(options);
    live.log_shift_ns = timing.shift_ns;
    live.log_paced = timing.pace;
    char shift[64];
    std::snprintf(shift, sizeof shift, "%.3f", NanosToSeconds(timing.shift_ns));
    EC_LOG(kInfo, "sources") << "log inputs on the daemon clock: record times + " << shift << " s"
                             << (timing.pace ? ", paced" : ", unpaced");
  }

  if (can.driver != CanDriver::kNone) {
    FusedPoseOptions fused;
    fused.fusion = options.fusion;
    fused.fusion.origin = OriginOf(gnss);
    fused.can = can.odometry;
    fused.lenient_dbc = can.lenient_dbc;
    try {
      auto source =
          std::make_unique<FusedPoseSource>(MakeGnss(gnss, timing), MakeCan(can, timing), fused);
      live.fused = source.get();
      live.poses = std::move(source);
    } catch (const InputError& e) {
      if (gnss.driver == GnssDriver::kNone) throw;
      live.can_disabled = e.what();
      EC_LOG(kError, "sources") << "CAN odometry disabled: " << e.what()
                                << "; poses from GNSS alone";
    }
  }
  if (!live.poses) live.poses = GnssOnly(gnss, timing);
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
    if (const auto* v = dynamic_cast<const V4l2Camera*>(live.camera_view)) {
      cam["dropped_frames"] = v->Stats().dropped_frames.load();
      cam["error_buffers"] = v->Stats().error_buffers.load();
      cam["conversion_errors"] = v->Stats().conversion_errors.load();
    } else if (const auto* a = dynamic_cast<const AravisCamera*>(live.camera_view)) {
      cam["incomplete_frames"] = a->Stats().incomplete_frames.load();
      cam["missing_packets"] = a->Stats().missing_packets.load();
      cam["dropped_frames"] = a->Stats().dropped_frames.load();
      cam["conversion_errors"] = a->Stats().conversion_errors.load();
    }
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
    if (live.fused->HasGnss()) j["gnss"] = {{"bad_input", s.gnss_bad_input.load()}};
    nlohmann::json dbc_errors = nlohmann::json::array();
    for (const std::string& e : live.fused->DbcErrors()) {
      if (dbc_errors.size() < 8) dbc_errors.push_back(e);
    }
    j["can"] = {{"frames", s.can_frames.load()},
                {"unknown_ids", s.can_unknown_ids.load()},
                {"short_frames", s.can_short_frames.load()},
                {"bad_values", s.can_bad_values.load()},
                {"bad_input", s.can_bad_input.load()},
                {"odometry", s.can_odometry.load()},
                {"dbc_errors", live.fused->DbcErrors().size()},
                {"dbc_error_lines", dbc_errors}};
    j["fusion"] = {{"fixes_used", s.fixes_used.load()}, {"odometry_used", s.odometry_used.load()},
                   {"ins_used", s.ins_used.load()},     {"rejected", s.rejected.load()},
                   {"reanchors", s.reanchors.load()},   {"outputs", s.outputs.load()}};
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
