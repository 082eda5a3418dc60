// Pose fusion on the real KITTI OXTS drive: the 447 records become NMEA
// fixes (RMC + GGA) and CAN speed / yaw-rate frames at 100 Hz with noise, a
// gyro bias and a wheel-speed scale error (fixed seed), written as an NMEA
// log and a candump log, and replayed through FusedPoseSource: the real
// NMEA parser, DBC decoder, log readers and filter. The fused trajectory is
// compared with the OXTS one at every record, also across a 5 s outage.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "core/common/pose.h"
#include "drivers/can/dbc.h"
#include "drivers/fusion/fused_pose_source.h"
#include "drivers/gnss/enu_frame.h"
#include "drivers/gnss/nmea.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

constexpr double kGeoidSeparationM = 47.5;  // any constant: GGA splits h into MSL + separation
constexpr double kGnssNoiseM = 0.02;        // RTK fixed, like KITTI's OXTS
constexpr double kSpeedNoiseMps = 0.03;
constexpr double kSpeedScaleError = 0.004;  // tyre radius off by 0.4 %
constexpr double kYawRateNoiseRadps = 0.2 * M_PI / 180;
constexpr double kGyroBiasRadps = 0.1 * M_PI / 180;
constexpr double kOutageS = 5.0;

// The motion a vehicle driving the OXTS trajectory would measure: a C1 curve
// (cubic Hermite) through the record positions smoothed by a local quadratic
// fit over +-4 records, with the fit's derivative as tangents. Not the raw
// records: they zig-zag by ~3 cm laterally at 10 Hz (chord headings jump by
// 2 degrees), which no car does. Not the OXTS velocity fields either: those
// disagree with the OXTS positions by up to 0.9 m over 5 s (the records' own
// pos_accuracy is 0.3-0.5 m). The fused poses are compared with the raw
// records, jitter included.
class Track {
 public:
  Track(const std::vector<OxtsRecord>& rec, const EnuFrame& enu) : rec_(rec) {
    std::vector<Eigen::Vector3d> raw;
    for (const auto& r : rec) raw.push_back(enu.Forward(r.lat_deg, r.lon_deg, r.alt_m));
    const int n = static_cast<int>(raw.size()), half = 4;
    for (int i = 0; i < n; ++i) {
      // Least-squares quadratic in (t - t_i) over the window, per axis.
      Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
      Eigen::Matrix3d atb = Eigen::Matrix3d::Zero();  // column k: axis k
      for (int j = std::max(0, i - half); j <= std::min(n - 1, i + half); ++j) {
        const double dt = NanosToSeconds(rec[j].time_ns - rec[i].time_ns);
        const Eigen::Vector3d a(1, dt, dt * dt);
        ata += a * a.transpose();
        atb += a * raw[j].transpose();
      }
      const Eigen::Matrix3d c = ata.ldlt().solve(atb);  // rows: constant, slope, curvature
      p_.push_back(c.row(0).transpose());
      m_.push_back(c.row(1).transpose());
    }
  }
  struct State {
    Eigen::Vector3d p, v, a;
    double vf;  // OXTS forward speed, only to detect standstill
  };
  State At(TimestampNs t) const {
    std::size_t i = 0;
    while (i + 2 < rec_.size() && rec_[i + 1].time_ns < t) ++i;
    const double h = NanosToSeconds(rec_[i + 1].time_ns - rec_[i].time_ns);
    const double s = std::clamp(NanosToSeconds(t - rec_[i].time_ns) / h, 0.0, 1.0);
    const double s2 = s * s, s3 = s2 * s;
    const Eigen::Vector3d &p0 = p_[i], &p1 = p_[i + 1];
    const Eigen::Vector3d m0 = m_[i] * h, m1 = m_[i + 1] * h;
    State st;
    st.p = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 +
           (s3 - s2) * m1;
    st.v = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * p1 +
            (3 * s2 - 2 * s) * m1) /
           h;
    st.a = ((12 * s - 6) * p0 + (6 * s - 4) * m0 + (-12 * s + 6) * p1 + (6 * s - 2) * m1) / (h * h);
    st.vf = rec_[i].vf + s * (rec_[i + 1].vf - rec_[i].vf);
    return st;
  }
  // What the vehicle's sensors report at t: the mean speed and turn rate
  // over the sampling interval ending at t (sensors integrate; sampling the
  // instantaneous curvature instead would alias). Wheel-speed sensors read
  // 0 below walking pace.
  static double Speed(const State& st) { return st.vf < 0.3 ? 0.0 : st.v.head<2>().norm(); }
  double MeanSpeed(TimestampNs t, DurationNs dt) const {
    const State a = At(t - dt), b = At(t);
    if (Speed(b) == 0.0) return 0.0;
    return (b.p - a.p).head<2>().norm() / NanosToSeconds(dt);
  }
  double MeanYawRate(TimestampNs t, DurationNs dt) const {
    const State a = At(t - dt), b = At(t);
    if (Speed(a) == 0.0 || Speed(b) == 0.0) return 0.0;
    const double turn =
        std::remainder(std::atan2(b.v.y(), b.v.x()) - std::atan2(a.v.y(), a.v.x()), 2 * M_PI);
    return turn / NanosToSeconds(dt);
  }

 private:
  const std::vector<OxtsRecord>& rec_;
  std::vector<Eigen::Vector3d> p_, m_;
};

std::string NmeaAngle(double deg, bool lat) {
  const double a = std::abs(deg);
  const int d = static_cast<int>(a);
  char buf[32];
  std::snprintf(buf, sizeof buf, lat ? "%02d%011.8f,%c" : "%03d%011.8f,%c", d, (a - d) * 60.0,
                lat ? (deg >= 0 ? 'N' : 'S') : (deg >= 0 ? 'E' : 'W'));
  return buf;
}

std::string Epoch(TimestampNs t, double lat, double lon, double h, double speed, double course) {
  const std::string cal = FormatCalendarTimestamp(t);  // YYYY-MM-DD hh:mm:ss.nnnnnnnnn
  const std::string hms =
      cal.substr(11, 2) + cal.substr(14, 2) + cal.substr(17, 2) + "." + cal.substr(20, 2);
  const std::string date = cal.substr(8, 2) + cal.substr(5, 2) + cal.substr(2, 2);
  char rmc[160], gga[160];
  std::snprintf(rmc, sizeof rmc, "GPRMC,%s,A,%s,%s,%.3f,%.2f,%s,,,D", hms.c_str(),
                NmeaAngle(lat, true).c_str(), NmeaAngle(lon, false).c_str(), speed * 3600 / 1852,
                course, date.c_str());
  std::snprintf(gga, sizeof gga, "GPGGA,%s,%s,%s,4,14,0.7,%.3f,M,%.2f,M,1.0,0001", hms.c_str(),
                NmeaAngle(lat, true).c_str(), NmeaAngle(lon, false).c_str(), h - kGeoidSeparationM,
                kGeoidSeparationM);
  return NmeaWithChecksum(rmc) + NmeaWithChecksum(gga);
}

struct RunResult {
  std::vector<double> t_s, err_xy, err_z;
  double max_xy = 0, max_xy_outage = 0, max_z = 0, rms_xy = 0;
  std::size_t records = 0, samples = 0;
  double rate_hz = 0;
};

RunResult RunDrive(const std::filesystem::path& drive, const testing::TempDir& dir,
                   double fix_rate_hz, double outage_start_s) {
  const KittiRawDrive kitti = KittiRawDrive::Open(drive);
  const auto& rec = kitti.OxtsRecords();
  EXPECT_EQ(rec.size(), 447u);
  const TimestampNs t0 = rec.front().time_ns, t1 = rec.back().time_ns;
  std::mt19937 rng(20260101);
  std::normal_distribution<double> n01(0.0, 1.0);
  EnuFrame enu(GeoOrigin{rec[0].lat_deg, rec[0].lon_deg, rec[0].alt_m, true});
  const Track track(rec, enu);

  // NMEA log: receiver epochs on whole multiples of the fix period.
  const auto nmea_path = dir / ("gnss-" + std::to_string(static_cast<int>(fix_rate_hz)) + ".nmea");
  {
    std::ofstream out(nmea_path, std::ios::binary);
    const DurationNs period = static_cast<DurationNs>(1e9 / fix_rate_hz);
    for (TimestampNs t = (t0 / period + 1) * period; t <= t1; t += period) {
      const double rel = NanosToSeconds(t - t0);
      if (rel >= outage_start_s && rel < outage_start_s + kOutageS) continue;
      const Track::State st = track.At(t);
      const Eigen::Vector3d p =
          st.p + Eigen::Vector3d(n01(rng), n01(rng), 2 * n01(rng)) * kGnssNoiseM;
      double lat, lon, h;
      enu.Reverse(p, &lat, &lon, &h);
      const double course = std::fmod(std::atan2(st.v.x(), st.v.y()) * 180 / M_PI + 360.0, 360.0);
      out << Epoch(t, lat, lon, h, st.v.head<2>().norm(), course);
    }
  }
  // candump log: speed and yaw rate at 100 Hz in the test DBC's encoding.
  const DbcDatabase db = DbcDatabase::Load(std::filesystem::path(EDGECARVE_SOURCE_DIR) /
                                           "tests/data/can/odometry.dbc");
  const DbcMessage* dyn = db.FindByName("VehicleDynamics");
  const auto can_path = dir / "odometry.log";
  {
    std::ofstream out(can_path);
    for (TimestampNs t = t0; t <= t1; t += 10 * kNanosPerMilli) {
      CanFrame f;
      f.id = dyn->id;
      f.len = 8;
      const DurationNs dt = 10 * kNanosPerMilli;
      const double v = track.MeanSpeed(t, dt) * (1 + kSpeedScaleError) + kSpeedNoiseMps * n01(rng);
      const double w = track.MeanYawRate(t, dt) + kGyroBiasRadps + kYawRateNoiseRadps * n01(rng);
      EncodeSignal(*dyn->FindSignal("VehicleSpeed"), v * 3.6, f.data.data());
      EncodeSignal(*dyn->FindSignal("YawRate"), w * 180 / M_PI, f.data.data());
      char ts[40];
      std::snprintf(ts, sizeof ts, "(%lld.%06lld)", static_cast<long long>(t / kNanosPerSecond),
                    static_cast<long long>((t % kNanosPerSecond) / 1000));
      out << ts << " can0 " << FormatCanFrame(f) << "\n";
    }
  }

  FusedPoseOptions o;
  o.can.dbc_path =
      (std::filesystem::path(EDGECARVE_SOURCE_DIR) / "tests/data/can/odometry.dbc").string();
  o.can.vehicle_speed = {"VehicleDynamics", "VehicleSpeed"};
  o.can.yaw_rate = {"VehicleDynamics", "YawRate"};
  o.fusion.output_rate_hz = 100;
  o.fusion.speed_noise_mps = kSpeedNoiseMps;
  o.fusion.yaw_rate_noise_radps = kYawRateNoiseRadps;
  NmeaSerialOptions no;
  no.device = nmea_path.string();
  FusedPoseSource src(std::make_unique<NmeaSerialStream>(no),
                      std::make_unique<CandumpLogInput>(can_path.string()), o);
  EXPECT_EQ(src.Start(), "");
  std::vector<StampedPose> fused;
  PoseSample s;
  ReadStatus st;
  while ((st = src.Read(&s, kNanosPerSecond)) == ReadStatus::kOk) {
    fused.push_back({s.time_ns, s.world_from_vehicle});
  }
  EXPECT_EQ(st, ReadStatus::kEndOfStream);
  std::printf("estimated gyro bias %.4f deg/s (true %.4f), speed scale %.5f (true %.5f)\n",
              src.Filter().GyroBias() * 180 / M_PI, kGyroBiasRadps * 180 / M_PI,
              src.Filter().SpeedScale(), 1 / (1 + kSpeedScaleError));
  EXPECT_EQ(src.Counters().bad_input.load(), 0u);
  EXPECT_EQ(src.FusionStats().rejected_jumps, 0u);
  EXPECT_TRUE(src.Origin().has_value());

  RunResult res;
  res.samples = fused.size();
  if (fused.size() < 2) return res;
  res.rate_hz = static_cast<double>(fused.size() - 1) /
                NanosToSeconds(fused.back().time_ns - fused.front().time_ns);
  EnuFrame truth_frame(*src.Origin());
  std::size_t j = 0;
  double sum2 = 0;
  for (const OxtsRecord& r : rec) {
    if (r.time_ns < fused.front().time_ns || r.time_ns > fused.back().time_ns) continue;
    while (j + 2 < fused.size() && fused[j + 1].time_ns < r.time_ns) ++j;
    const Rigid3d p = InterpolatePose(fused[j], fused[j + 1], r.time_ns);
    const Eigen::Vector3d truth = truth_frame.Forward(r.lat_deg, r.lon_deg, r.alt_m);
    const Eigen::Vector3d d = p.translation() - truth;
    const double rel = NanosToSeconds(r.time_ns - t0);
    res.t_s.push_back(rel);
    res.err_xy.push_back(d.head<2>().norm());
    res.err_z.push_back(std::abs(d.z()));
    res.max_xy = std::max(res.max_xy, d.head<2>().norm());
    res.max_z = std::max(res.max_z, std::abs(d.z()));
    if (rel >= outage_start_s && rel < outage_start_s + kOutageS + 0.5) {
      res.max_xy_outage = std::max(res.max_xy_outage, d.head<2>().norm());
    }
    sum2 += d.head<2>().squaredNorm();
    ++res.records;
  }
  res.rms_xy = std::sqrt(sum2 / static_cast<double>(res.records));
  return res;
}

void Report(const RunResult& r, double rate, double outage_start_s, bool curve) {
  // Per-second maxima: the error curve recorded in docs/DRIVERS.md.
  std::printf(
      "fix rate %.0f Hz, outage %.0f-%.0f s: %zu records compared, %zu poses at %.1f Hz, max xy "
      "%.3f m "
      "(outage %.3f m), rms xy %.3f m, max |z| %.3f m\n",
      rate, outage_start_s, outage_start_s + kOutageS, r.records, r.samples, r.rate_hz, r.max_xy,
      r.max_xy_outage, r.rms_xy, r.max_z);
  if (!curve) return;
  std::printf("  second  max_xy_m  max_z_m\n");
  for (int sec = 0; sec <= static_cast<int>(r.t_s.back()); ++sec) {
    double mx = 0, mz = 0;
    for (std::size_t i = 0; i < r.t_s.size(); ++i) {
      if (static_cast<int>(r.t_s[i]) == sec) {
        mx = std::max(mx, r.err_xy[i]);
        mz = std::max(mz, r.err_z[i]);
      }
    }
    const bool outage = sec >= outage_start_s && sec < outage_start_s + kOutageS;
    std::printf("  %6d  %8.3f  %7.3f%s\n", sec, mx, mz, outage ? "  outage" : "");
  }
}

class KittiFusionTest : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(KittiFusionTest, StaysWithin30CentimetresIncludingOutage) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive);
  testing::TempDir dir;
  const auto [rate, outage_start] = GetParam();
  const RunResult r = RunDrive(drive, dir, rate, outage_start);
  ASSERT_GT(r.records, 430u);  // initialised within the first fixes
  Report(r, rate, outage_start,
         (rate == 5.0 && outage_start == 20.0) || (rate == 1.0 && outage_start == 10.0));
  EXPECT_GE(r.rate_hz, 99.0);
  EXPECT_LT(r.max_xy, 0.3);
  EXPECT_LT(r.max_xy_outage, 0.3);
  EXPECT_LT(r.rms_xy, 0.08);
}

// Outages at speed (10-15 s), in the slow left turn (20-25 s) and while
// braking for the final stop (35-40 s). Not earlier: the filter needs about
// 10 fixes to learn the gyro bias and wheel-speed scale (at 1 Hz with an
// outage from 5 s the error reaches 0.8 m).
INSTANTIATE_TEST_SUITE_P(FixRatesAndOutages, KittiFusionTest,
                         ::testing::Combine(::testing::Values(1.0, 5.0, 10.0),
                                            ::testing::Values(10.0, 20.0, 35.0)),
                         [](const auto& param_info) {
                           return std::to_string(static_cast<int>(std::get<0>(param_info.param))) +
                                  "Hz_outage_at_" +
                                  std::to_string(static_cast<int>(std::get<1>(param_info.param))) +
                                  "s";
                         });

}  // namespace
}  // namespace edgecarve
