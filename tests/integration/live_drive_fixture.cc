#include "tests/integration/live_drive_fixture.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "drivers/can/dbc.h"
#include "drivers/gnss/enu_frame.h"
#include "drivers/gnss/nmea.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"

namespace edgecarve::testing {
namespace {

namespace fs = std::filesystem;

constexpr double kGeoidSeparationM = 47.0;
constexpr DurationNs kCanPeriodNs = 10 * kNanosPerMilli;

fs::path SourceDbc() { return fs::path(EDGECARVE_SOURCE_DIR) / "tests/data/can/odometry.dbc"; }

std::string NmeaAngle(double deg, bool lat) {
  const double a = std::abs(deg);
  const int d = static_cast<int>(a);
  char buf[40];
  std::snprintf(buf, sizeof buf, lat ? "%02d%011.8f,%c" : "%03d%011.8f,%c", d, (a - d) * 60.0,
                lat ? (deg >= 0 ? 'N' : 'S') : (deg >= 0 ? 'E' : 'W'));
  return buf;
}

// RMC (date, speed, course) then GGA (the epoch) for one fix.
std::string Epoch(TimestampNs t, double lat, double lon, double h, double speed_mps,
                  double course_deg) {
  const std::string cal = FormatCalendarTimestamp(t);  // YYYY-MM-DD hh:mm:ss.nnnnnnnnn
  const std::string hms =
      cal.substr(11, 2) + cal.substr(14, 2) + cal.substr(17, 2) + "." + cal.substr(20, 2);
  const std::string date = cal.substr(8, 2) + cal.substr(5, 2) + cal.substr(2, 2);
  char rmc[200], gga[200];
  std::snprintf(rmc, sizeof rmc, "GPRMC,%s,A,%s,%s,%.3f,%.2f,%s,,,D", hms.c_str(),
                NmeaAngle(lat, true).c_str(), NmeaAngle(lon, false).c_str(),
                speed_mps * 3600 / 1852, course_deg, date.c_str());
  std::snprintf(gga, sizeof gga, "GPGGA,%s,%s,%s,4,14,0.7,%.3f,M,%.2f,M,1.0,0001", hms.c_str(),
                NmeaAngle(lat, true).c_str(), NmeaAngle(lon, false).c_str(), h - kGeoidSeparationM,
                kGeoidSeparationM);
  return NmeaWithChecksum(rmc) + NmeaWithChecksum(gga);
}

std::string CandumpTime(TimestampNs t) {
  char ts[48];
  std::snprintf(ts, sizeof ts, "(%lld.%06lld)", static_cast<long long>(t / kNanosPerSecond),
                static_cast<long long>((t % kNanosPerSecond) / 1000));
  return ts;
}

}  // namespace

LiveDrive MakeLiveDrive(const fs::path& out, int frames, double fps, std::string* why) {
  LiveDrive drive;
  drive.fps = fps;
  const fs::path sim = BuiltProgram("edgecarve-sim");
  if (!fs::exists(sim)) {
    *why = "edgecarve-sim not built at " + sim.string();
    return drive;
  }
  // Low resolution and no body roll/pitch: the fused poses carry no roll
  // (no INS here), so the rendered camera must not roll either.
  std::string output;
  char fps_text[32];
  std::snprintf(fps_text, sizeof fps_text, "%g", fps);
  const int rc = RunCommand("'" + sim.string() + "' --out '" + out.string() + "' --frames " +
                                std::to_string(frames) + " --fps " + fps_text +
                                " --speed 5 --width 320 --height 240 --fx 230 --fy 230"
                                " --cx 160 --cy 120 --no-lidar --no-gt-mesh --supersampling 1"
                                " --body-motion 0 --seed 3",
                            &output);
  if (rc != 0) {
    *why = "edgecarve-sim failed: " + output;
    return drive;
  }
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (entry.is_directory() && entry.path().filename() == "image_00") {
      drive.dir = entry.path().parent_path();
      break;
    }
  }
  if (drive.dir.empty()) {
    *why = "no drive folder under " + out.string();
    return drive;
  }
  const KittiRawDrive kitti = KittiRawDrive::Open(drive.dir);
  drive.intrinsics = kitti.Intrinsics();
  drive.vehicle_from_camera = kitti.ImuFromCamera();
  drive.origin = kitti.Origin();
  for (std::size_t i = 0; i < kitti.NumFrames(); ++i) {
    drive.frame_times.push_back(kitti.FrameTime(i));
    const cv::Mat img = cv::imread(kitti.ImagePath(i).string(), cv::IMREAD_GRAYSCALE);
    drive.frames.emplace_back(img.datastart, img.dataend);
  }
  return drive;
}

LogFiles WriteLogs(const LiveDrive& drive, const fs::path& dir, bool bad_input) {
  LogFiles logs;
  logs.nmea = dir / "drive.nmea";
  logs.candump = dir / "drive-can.log";
  logs.dbc = dir / (bad_input ? "odometry-with-errors.dbc" : "odometry.dbc");
  const KittiRawDrive kitti = KittiRawDrive::Open(drive.dir);
  const auto& rec = kitti.OxtsRecords();
  const EnuFrame enu(drive.origin);
  std::vector<Eigen::Vector3d> p;
  for (const auto& r : rec) p.push_back(enu.Forward(r.lat_deg, r.lon_deg, r.alt_m));

  {  // NMEA: one epoch per OXTS record (= per frame), bad lines in between.
    std::ofstream out(logs.nmea, std::ios::binary);
    for (std::size_t i = 0; i < rec.size(); ++i) {
      const std::size_t j = std::min(i + 1, rec.size() - 1), k = j == i ? i - 1 : i;
      const Eigen::Vector3d v = (p[j] - p[k]) / NanosToSeconds(rec[j].time_ns - rec[k].time_ns);
      const double course = std::fmod(std::atan2(v.x(), v.y()) * 180 / M_PI + 360.0, 360.0);
      out << Epoch(rec[i].time_ns, rec[i].lat_deg, rec[i].lon_deg, rec[i].alt_m, v.head<2>().norm(),
                   course);
      if (bad_input && i % 6 == 3) {
        out << "$GPGGA,garbage,,,*7Q\r\n";  // corrupt sentence
        std::string rmc = NmeaWithChecksum("GPRMC,000000.00,A,0000.0,N,00000.0,E,0,0,010170,,,A");
        rmc[rmc.size() - 3] = rmc[rmc.size() - 3] == '0' ? '1' : '0';  // bad checksum
        out << rmc;
        logs.bad.corrupt_sentences += 2;
      }
    }
  }
  {  // candump: speed and yaw rate at 100 Hz over each 10 ms interval.
    const DbcDatabase db = DbcDatabase::Load(SourceDbc());
    const DbcMessage* dyn = db.FindByName("VehicleDynamics");
    std::ofstream out(logs.candump);
    int n = 0;
    for (TimestampNs t = rec.front().time_ns + kCanPeriodNs; t <= rec.back().time_ns;
         t += kCanPeriodNs, ++n) {
      std::size_t i = 0;
      const TimestampNs mid = t - kCanPeriodNs / 2;
      while (i + 2 < rec.size() && rec[i + 1].time_ns <= mid) ++i;
      const double dt = NanosToSeconds(rec[i + 1].time_ns - rec[i].time_ns);
      const double speed = (p[i + 1] - p[i]).head<2>().norm() / dt;
      const double yaw_rate = std::remainder(rec[i + 1].yaw - rec[i].yaw, 2 * M_PI) / dt;
      CanFrame f;
      f.id = dyn->id;
      f.len = 8;
      EncodeSignal(*dyn->FindSignal("VehicleSpeed"), speed * 3.6, f.data.data());
      EncodeSignal(*dyn->FindSignal("YawRate"), yaw_rate * 180 / M_PI, f.data.data());
      out << CandumpTime(t) << " can0 " << FormatCanFrame(f) << "\n";
      if (bad_input && n % 50 == 25) {
        out << CandumpTime(t) << " can0 7AB#0102030405060708\n";  // not in the DBC
        ++logs.bad.unknown_can_frames;
      }
      if (bad_input && n == 120) {
        out << "(garbage) can0 1B0#zz\n";
        ++logs.bad.malformed_can_lines;
      }
    }
  }
  {  // The DBC, with two malformed lines appended when asked.
    std::ifstream in(SourceDbc(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    std::ofstream out(logs.dbc, std::ios::binary);
    out << text.str();
    if (bad_input) {
      out << "\nBO_ 1999 Broken: 8 X\n"
             " SG_ TooFar : 99|16@1+ (0.01,0) [0|1] \"\" X\n"  // outside the 8 bytes
             "\nBO_ notanumber Junk: 8 X\n";
      logs.bad.dbc_errors = 2;
    }
  }
  return logs;
}

std::string LiveConfig(const LiveDrive& drive, const LogFiles& logs, const std::string& camera_yaml,
                       TimestampNs epoch_realtime_ns) {
  const Rigid3d& x = drive.vehicle_from_camera;
  const Eigen::Matrix3d r = x.linear();
  // R = Rz(yaw) Ry(pitch) Rx(roll), as ExtrinsicOptions expects.
  const double roll = std::atan2(r(2, 1), r(2, 2)) * 180 / M_PI;
  const double pitch = -std::asin(std::clamp(r(2, 0), -1.0, 1.0)) * 180 / M_PI;
  const double yaw = std::atan2(r(1, 0), r(0, 0)) * 180 / M_PI;
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "snapshots: {period_s: 1, keep: 3, view_period_s: 0.2}\n"
                "budget: {frame_budget_ms: 60000}\n"
                "sources:\n"
                "  camera: {fx: %.9g, fy: %.9g, cx: %.9g, cy: %.9g, %s}\n"
                "  gnss:\n"
                "    driver: nmea_log\n"
                "    origin: [%.12g, %.12g, %.9g]\n"
                "    nmea_log: {path: '%s'}\n"
                "  can:\n"
                "    driver: candump_log\n"
                "    candump_log: {path: '%s', interface: can0}\n"
                "    odometry:\n"
                "      dbc_path: '%s'\n"
                "      vehicle_speed: {message: VehicleDynamics, signal: VehicleSpeed}\n"
                "      yaw_rate: {message: VehicleDynamics, signal: YawRate}\n"
                "  log_replay: {log_start_ns: %lld, anchor_realtime_ns: %lld}\n"
                "  vehicle_from_camera:\n"
                "    from_source: false\n"
                "    translation_m: [%.12g, %.12g, %.12g]\n"
                "    rpy_deg: [%.12g, %.12g, %.12g]\n"
                "  frame_queue: 96\n"
                "  max_frame_lag: 96\n"
                "  pose_wait_ms: 3000\n",
                drive.intrinsics.fx, drive.intrinsics.fy, drive.intrinsics.cx, drive.intrinsics.cy,
                camera_yaml.c_str(), drive.origin.latitude_deg, drive.origin.longitude_deg,
                drive.origin.altitude_m, logs.nmea.c_str(), logs.candump.c_str(), logs.dbc.c_str(),
                static_cast<long long>(drive.frame_times.front()),
                static_cast<long long>(epoch_realtime_ns), x.translation().x(), x.translation().y(),
                x.translation().z(), roll, pitch, yaw);
  return buf;
}

std::string WriteRawFrames(const LiveDrive& drive, const fs::path& dir) {
  std::string list;
  for (std::size_t i = 0; i < drive.frames.size(); ++i) {
    const fs::path f = dir / ("frame-" + std::to_string(i) + ".raw");
    std::ofstream(f, std::ios::binary)
        .write(reinterpret_cast<const char*>(drive.frames[i].data()),
               static_cast<std::streamsize>(drive.frames[i].size()));
    list += (list.empty() ? "" : ":") + f.string();
  }
  return list;
}

}  // namespace edgecarve::testing
