// FusedPoseSource on live inputs: CAN frames through a socketpair standing
// in for CAN_RAW (the production recvmsg loop) and NMEA through a pty
// (termios path), including a CAN bus that goes away and comes back.
#include "drivers/fusion/fused_pose_source.h"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <pty.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

#include "core/common/error.h"
#include "drivers/gnss/nmea.h"

namespace edgecarve {
namespace {

std::string Dbc() {
  return (std::filesystem::path(EDGECARVE_SOURCE_DIR) / "tests/data/can/odometry.dbc").string();
}

class FusedLiveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char name[256];
    ASSERT_EQ(openpty(&pty_master_, &pty_slave_, name, nullptr, nullptr), 0);
    pty_path_ = name;
    db_ = DbcDatabase::Load(Dbc());
  }
  void TearDown() override {
    for (int fd : {pty_master_, pty_slave_, can_peer_})
      if (fd >= 0) close(fd);
  }
  // Socket factory: each (re)open gets a fresh socketpair; the test keeps
  // the other end as the "bus".
  CanRawInput::SocketFactory Factory() {
    return [this](const std::string& ifname) {
      if (refuse_opens_ > 0) {
        --refuse_opens_;
        throw InputError(ifname, "SIOCGIFINDEX: No such device");
      }
      int sv[2];
      EXPECT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv), 0);
      if (can_peer_ >= 0) close(can_peer_);
      can_peer_ = sv[0];
      return sv[1];
    };
  }
  void SendOdometry(double speed_mps, double yaw_rate_radps) {
    if (can_peer_ < 0) return;  // bus down: frames are lost
    const DbcMessage* m = db_.FindByName("VehicleDynamics");
    can_frame f{};
    f.can_id = m->id;
    f.len = 8;
    EncodeSignal(*m->FindSignal("VehicleSpeed"), speed_mps * 3.6, f.data);
    EncodeSignal(*m->FindSignal("YawRate"), yaw_rate_radps * 180 / M_PI, f.data);
    ASSERT_EQ(write(can_peer_, &f, sizeof f), static_cast<ssize_t>(sizeof f));
  }
  void SendFix(TimestampNs t, double east_m) {
    // 49 N, 8 E plus east_m; RMC first for the date.
    const std::string cal = FormatCalendarTimestamp(t);
    const std::string hms =
        cal.substr(11, 2) + cal.substr(14, 2) + cal.substr(17, 2) + "." + cal.substr(20, 2);
    const std::string date = cal.substr(8, 2) + cal.substr(5, 2) + cal.substr(2, 2);
    const double lon_min = east_m / (6378137.0 * std::cos(49 * M_PI / 180)) * 180 / M_PI * 60;
    char lon[32];
    std::snprintf(lon, sizeof lon, "00800.%07d", static_cast<int>(std::lround(lon_min * 1e7)));
    const std::string s = NmeaWithChecksum("GPRMC," + hms + ",A,4900.0000000,N," + lon +
                                           ",E,19.44,90.0," + date + ",,,D") +
                          NmeaWithChecksum("GPGGA," + hms + ",4900.0000000,N," + lon +
                                           ",E,4,12,0.7,100.0,M,48.0,M,,");
    ASSERT_EQ(write(pty_master_, s.data(), s.size()), static_cast<ssize_t>(s.size()));
  }

  int pty_master_ = -1, pty_slave_ = -1, can_peer_ = -1, refuse_opens_ = 0;
  std::string pty_path_;
  DbcDatabase db_;
};

TEST_F(FusedLiveTest, PosesFromLiveCanAndNmeaWithCanReconnect) {
  FusedPoseOptions o;
  o.can.dbc_path = Dbc();
  o.can.vehicle_speed = {"VehicleDynamics", "VehicleSpeed"};
  o.can.yaw_rate = {"VehicleDynamics", "YawRate"};
  o.fusion.reorder_window_ns = 50 * kNanosPerMilli;
  o.backoff.initial_ns = 20 * kNanosPerMilli;
  NmeaSerialOptions no;
  no.device = pty_path_;
  FusedPoseSource src(std::make_unique<NmeaSerialStream>(no),
                      std::make_unique<CanRawInput>("vcan-test", Factory()), o);
  ASSERT_EQ(src.Start(), "");
  close(pty_slave_);
  pty_slave_ = -1;

  // 1.5 s of driving east at 10 m/s: CAN at 100 Hz, fixes at 5 Hz, all
  // stamped with the receive clock (CAN: SO_TIMESTAMP; NMEA: epoch time).
  std::vector<PoseSample> poses;
  PoseSample s;
  const TimestampNs t0 = (RealtimeNowNs() / (200 * kNanosPerMilli) + 1) * 200 * kNanosPerMilli;
  while (RealtimeNowNs() < t0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  for (int k = 0; k < 150; ++k) {
    SendOdometry(10.0, 0.0);
    if (k % 20 == 0) {
      // A receiver's epoch is a few ms before its sentence arrives.
      const TimestampNs epoch = RealtimeNowNs() / (10 * kNanosPerMilli) * 10 * kNanosPerMilli;
      SendFix(epoch, 10.0 * NanosToSeconds(epoch - t0));
    }
    if (k == 75) {  // the CAN bus goes away for a moment
      close(can_peer_);
      can_peer_ = -1;
      refuse_opens_ = 2;
    }
    const TimestampNs until = MonotonicNowNs() + 10 * kNanosPerMilli;
    while (MonotonicNowNs() < until) {
      if (src.Read(&s, 2 * kNanosPerMilli) == ReadStatus::kOk) poses.push_back(s);
    }
  }
  ASSERT_GT(poses.size(), 50u);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    ASSERT_EQ(poses[i].time_ns - poses[i - 1].time_ns, 10 * kNanosPerMilli);  // 100 Hz grid
  }
  const Eigen::Vector3d last = poses.back().world_from_vehicle.translation();
  const double expected_east = NanosToSeconds(poses.back().time_ns - t0) * 10.0;
  EXPECT_NEAR(last.x(), expected_east, 0.5);
  EXPECT_NEAR(last.y(), 0.0, 0.3);
  EXPECT_EQ(src.FusionStats().rejected_backwards, 0u);
  EXPECT_GE(src.FusionStats().fixes_used, 7u);
  EXPECT_EQ(src.Counters().reconnects.load(), 1u);
  EXPECT_GE(src.Counters().device_errors.load(), 3u);  // the loss + two refused opens
  ASSERT_NE(src.CanStats(), nullptr);
  EXPECT_GT(src.CanStats()->odometry, 100u);
  ASSERT_TRUE(src.Origin().has_value());
  EXPECT_NEAR(src.Origin()->latitude_deg, 49.0, 1e-9);
}

TEST(FusedPoseSourceTest, ConfigurationErrors) {
  FusedPoseOptions o;
  EXPECT_THROW(FusedPoseSource(nullptr, nullptr, o), InputError);
  o.can.dbc_path = "/nonexistent.dbc";
  o.can.vehicle_speed = {"VehicleDynamics", "VehicleSpeed"};
  try {
    FusedPoseSource src(nullptr, std::make_unique<CandumpLogInput>("/dev/null"), o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent.dbc"), std::string::npos);
  }
}

}  // namespace
}  // namespace edgecarve
