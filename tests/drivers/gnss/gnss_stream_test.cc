// NMEA through a real pty (termios path), gpsd JSON through a local fake
// server on a Unix socket, and GnssPoseSource's ENU output and reconnects.
#include "drivers/gnss/gnss_stream.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <thread>

#include "core/common/error.h"
#include "core/common/options.h"
#include "drivers/gnss/enu_frame.h"
#include "drivers/gnss/gnss_pose_source.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

struct Pty {
  int master = -1, slave = -1;
  std::string path;
  Pty() {
    char name[256];
    EXPECT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);
    path = name;
  }
  ~Pty() { CloseAll(); }
  void CloseAll() {
    if (slave >= 0) close(slave);
    if (master >= 0) close(master);
    slave = master = -1;
  }
  void Write(const std::string& s) const {
    ASSERT_EQ(write(master, s.data(), s.size()), static_cast<ssize_t>(s.size()));
  }
};

std::string Epoch(int k) {
  char t[24];  // room for any int: GCC checks -Wformat-truncation against INT_MIN
  std::snprintf(t, sizeof t, "1200%02d.00", k);
  return NmeaWithChecksum(std::string("GPRMC,") + t +
                          ",A,4900.0000,N,00800.0000,E,10.0,90.0,010125,,,A") +
         NmeaWithChecksum(std::string("GPGGA,") + t + ",4900.0000,N,00800.00" +
                          std::to_string(10 + k) + ",E,4,10,0.7,100.0,M,48.0,M,,");
}

TEST(NmeaSerialTest, ReadsThroughPtyAndReportsLoss) {
  Pty pty;
  NmeaSerialOptions o;
  o.device = pty.path;
  o.baud = 9600;
  ASSERT_EQ(CheckMessage(o), "");
  NmeaSerialStream s(o);
  ASSERT_EQ(s.Open(), "");
  close(pty.slave);  // the stream has its own descriptor
  pty.slave = -1;
  GnssFix fix;
  EXPECT_EQ(s.Next(&fix, 30 * kNanosPerMilli), ReadStatus::kTimeout);
  // Partial writes across reads and garbage between sentences.
  const std::string e0 = Epoch(0);
  pty.Write(e0.substr(0, 20));
  EXPECT_EQ(s.Next(&fix, 30 * kNanosPerMilli), ReadStatus::kTimeout);
  pty.Write(e0.substr(20) + "$GPGGA,corrupt*00\r\n" + Epoch(1));
  ASSERT_EQ(s.Next(&fix, kNanosPerSecond), ReadStatus::kOk);
  EXPECT_EQ(fix.time_ns, *ParseCalendarTimestamp("2025-01-01 12:00:00"));
  EXPECT_NEAR(fix.speed_mps, 10.0 * 1852 / 3600, 1e-9);
  ASSERT_EQ(s.Next(&fix, kNanosPerSecond), ReadStatus::kOk);
  EXPECT_EQ(fix.time_ns, *ParseCalendarTimestamp("2025-01-01 12:00:01"));
  EXPECT_EQ(s.BadInput(), 1u);
  pty.CloseAll();  // adapter unplugged: reads fail with EIO
  EXPECT_EQ(s.Next(&fix, kNanosPerSecond), ReadStatus::kLost);
}

TEST(NmeaSerialTest, OpenErrorNamesDevice) {
  NmeaSerialOptions o;
  o.device = "/dev/nonexistent-gnss";
  NmeaSerialStream s(o);
  const std::string err = s.Open();
  EXPECT_NE(err.find("/dev/nonexistent-gnss: open: No such file or directory"), std::string::npos)
      << err;
  o.baud = 1234;
  EXPECT_NE(CheckMessage(o), "");
}

TEST(GnssPoseSourceTest, EnuPosesAndReconnectAfterLoss) {
  testing::TempDir dir;
  const auto link = dir / "gps0";
  auto pty = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty->path, link);
  NmeaSerialOptions o;
  o.device = link.string();
  GnssPoseOptions po;
  po.backoff.initial_ns = 20 * kNanosPerMilli;
  GnssPoseSource src(std::make_unique<NmeaSerialStream>(o), po);
  ASSERT_EQ(src.Start(), "");
  EXPECT_FALSE(src.Origin());
  pty->Write(Epoch(0) + Epoch(1));
  PoseSample a, b;
  ASSERT_EQ(src.Read(&a, kNanosPerSecond), ReadStatus::kOk);
  ASSERT_EQ(src.Read(&b, kNanosPerSecond), ReadStatus::kOk);
  ASSERT_TRUE(src.Origin());
  EXPECT_NEAR(src.Origin()->latitude_deg, 49.0, 1e-12);
  EXPECT_NEAR(src.Origin()->altitude_m, 148.0, 1e-9);  // MSL 100 + separation 48
  EXPECT_NEAR(a.world_from_vehicle.translation().norm(), 0.0, 1e-6);
  // 0.0001 arc-minute of longitude east at 49 N.
  const double expected_east = 1e-4 / 60 * M_PI / 180 * 6378137 * std::cos(49 * M_PI / 180);
  EXPECT_NEAR(b.world_from_vehicle.translation().x(), expected_east, 0.01 * expected_east);
  EXPECT_NEAR(b.world_from_vehicle.translation().y(), 0.0, 1e-3);
  // Course 90 (east, clockwise from north) is ENU yaw 0.
  EXPECT_NEAR(b.world_from_vehicle.linear()(0, 0), 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(b.position_sigma_m, 0.02);

  pty.reset();  // device vanishes
  EXPECT_EQ(src.Read(&b, kNanosPerSecond), ReadStatus::kLost);
  EXPECT_EQ(src.Read(&b, 50 * kNanosPerMilli), ReadStatus::kTimeout);  // dangling link
  pty = std::make_unique<Pty>();
  std::filesystem::remove(link);
  std::filesystem::create_symlink(pty->path, link);
  // A reopened port may deliver a partial line first; the next epoch counts.
  std::thread writer([&] {
    for (int k = 2; k < 40; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      pty->Write(Epoch(k));
    }
  });
  ReadStatus st = ReadStatus::kTimeout;
  for (int i = 0; i < 100 && st != ReadStatus::kOk; ++i) st = src.Read(&b, 50 * kNanosPerMilli);
  writer.join();
  ASSERT_EQ(st, ReadStatus::kOk);
  EXPECT_GT(b.time_ns, a.time_ns);
  EXPECT_EQ(src.Counters().reconnects.load(), 1u);
  EXPECT_GE(src.Counters().device_errors.load(), 2u);  // the loss + at least one failed retry
  src.Stop();
}

class FakeGpsd {
 public:
  explicit FakeGpsd(const std::string& path) {
    fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    EXPECT_EQ(bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    EXPECT_EQ(listen(fd_, 1), 0);
  }
  ~FakeGpsd() {
    if (thread_.joinable()) thread_.join();
    close(fd_);
  }
  // Serves one client: banner, waits for ?WATCH, sends `reports`, closes.
  void Serve(std::vector<std::string> reports) {
    thread_ = std::thread([this, reports] {
      const int c = accept(fd_, nullptr, nullptr);
      const std::string banner =
          R"({"class":"VERSION","release":"3.22","rev":"3.22","proto_major":3,"proto_minor":14})"
          "\n";
      (void)!write(c, banner.data(), banner.size());
      char buf[256] = {};
      const ssize_t n = read(c, buf, sizeof buf - 1);
      watch_ = std::string(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
      for (const auto& r : reports) (void)!write(c, r.data(), r.size());
      close(c);
    });
  }
  std::string Watch() {
    thread_.join();
    return watch_;
  }

 private:
  int fd_;
  std::thread thread_;
  std::string watch_;
};

TEST(GpsdTest, TpvReportsThroughUnixSocket) {
  testing::TempDir dir;
  const std::string path = (dir / "gpsd.sock").string();
  FakeGpsd server(path);
  server.Serve({
      R"({"class":"DEVICES","devices":[{"class":"DEVICE","path":"/dev/ttyS0"}]})"
      "\n",
      R"({"class":"TPV","device":"/dev/ttyS0","mode":1,"time":"2025-01-01T12:00:00.000Z"})"
      "\n",
      R"({"class":"TPV","device":"/dev/ttyS0","mode":3,"status":3,"time":"2025-01-01T12:00:00.200Z",)"
      R"("lat":49.0,"lon":8.0,"altHAE":566.5,"altMSL":519.5,"geoidSep":47.0,"speed":5.5,"track":45.0,"eph":0.04})"
      "\n",
      "{not json\n",
      R"({"class":"SKY","satellites":[]})"
      "\n",
      R"({"class":"TPV","mode":2,"time":"2025-01-01T12:00:00.400Z","lat":49.1,"lon":8.1,"alt":500.0})"
      "\n",
  });
  GpsdOptions o;
  o.unix_socket = path;
  ASSERT_EQ(CheckMessage(o), "");
  GpsdStream s(o);
  ASSERT_EQ(s.Open(), "");
  GnssFix fix;
  ASSERT_EQ(s.Next(&fix, 2 * kNanosPerSecond), ReadStatus::kOk);
  EXPECT_EQ(fix.time_ns, *ParseCalendarTimestamp("2025-01-01 12:00:00.2"));
  EXPECT_EQ(fix.quality, FixQuality::kRtkFixed);
  EXPECT_DOUBLE_EQ(fix.altitude_msl_m, 519.5);
  EXPECT_DOUBLE_EQ(fix.EllipsoidalHeight(), 566.5);
  EXPECT_DOUBLE_EQ(fix.speed_mps, 5.5);
  EXPECT_DOUBLE_EQ(fix.course_deg, 45.0);
  EXPECT_DOUBLE_EQ(fix.horizontal_sigma_m, 0.02);
  ASSERT_EQ(s.Next(&fix, 2 * kNanosPerSecond), ReadStatus::kOk);
  EXPECT_EQ(fix.quality, FixQuality::kGps);
  EXPECT_DOUBLE_EQ(fix.altitude_msl_m, 500.0);
  EXPECT_DOUBLE_EQ(fix.horizontal_sigma_m, 2.5);
  EXPECT_EQ(s.BadInput(), 1u);
  EXPECT_EQ(s.Next(&fix, 2 * kNanosPerSecond), ReadStatus::kLost);  // gpsd went away
  EXPECT_EQ(server.Watch(), "?WATCH={\"enable\":true,\"json\":true};\n");
}

TEST(GpsdTest, ReportErrors) {
  GnssFix f;
  const NmeaOptions sig;
  EXPECT_FALSE(ParseGpsdReport(R"({"class":"VERSION"})", "t", sig, &f));
  EXPECT_THROW(ParseGpsdReport(R"({"class":"ERROR","message":"bad"})", "t", sig, &f), InputError);
  EXPECT_THROW(ParseGpsdReport(R"([1,2])", "t", sig, &f), InputError);
  EXPECT_THROW(
      ParseGpsdReport(R"({"class":"TPV","mode":3,"time":"2025-01-01T12:00:00Z","lat":91,"lon":1})",
                      "t", sig, &f),
      InputError);
  EXPECT_THROW(ParseGpsdReport(R"({"class":"TPV","mode":3,"time":"yesterday","lat":1,"lon":1})",
                               "t", sig, &f),
               InputError);
  GpsdOptions o;
  o.host = "localhost";  // names would need DNS; numeric only
  EXPECT_NE(CheckMessage(o), "");
  o.host = "127.0.0.1";
  o.port = 1;
  GpsdStream refused(o);
  EXPECT_NE(refused.Open().find("connect: Connection refused"), std::string::npos);
}

TEST(EnuFrameTest, MatchesPlatformNotesNumbers) {
  EnuFrame enu(GeoOrigin{49.0, 8.4, 100.0, true});
  const Eigen::Vector3d p = enu.Forward(49.0009, 8.4, 100.0);
  EXPECT_NEAR(p.y(), 100.091, 0.001);  // GeographicLib ENU value from the notes
  EXPECT_NEAR(p.x(), 0.0, 1e-6);
  double lat, lon, h;
  enu.Reverse(p, &lat, &lon, &h);
  EXPECT_NEAR(lat, 49.0009, 1e-12);
  EXPECT_NEAR(h, 100.0, 1e-6);
  EXPECT_NEAR(EnuYawFromHeadingDeg(0), M_PI / 2, 1e-12);
  EXPECT_NEAR(EnuYawFromHeadingDeg(270), M_PI, 1e-12);
  EXPECT_NEAR(EnuYawFromHeadingDeg(180), -M_PI / 2, 1e-12);
}

}  // namespace
}  // namespace edgecarve
