#include "daemon/config.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <tuple>
#include <utility>
#include <vector>

#include "core/common/error.h"

namespace edgecarve {
namespace {

// The message of the InputError a config text raises ("" when it parses).
std::string ErrorOf(const std::string& text) {
  try {
    ParseConfig(text, "test.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

TEST(ConfigTest, EmptyFileGivesDefaults) {
  const DaemonOptions options = ParseConfig("", "empty.yaml");
  EXPECT_EQ(options.server.max_clients, 64);
  EXPECT_EQ(options.state_dir, "/var/lib/edgecarve");
  EXPECT_TRUE(options.Check().empty());
}

TEST(ConfigTest, ParsesNestedValuesOfEveryKind) {
  const DaemonOptions o = ParseConfig(
      "state_dir: /tmp/x\n"
      "server:\n  max_clients: 100\n  socket_group: video\n  enabled: false\n"
      "snapshots: {period_s: 2.5, keep: 3}\n"
      "sources:\n  replay: {path: /data/drive, rate: max}\n"
      "  vehicle_from_camera: {translation_m: [1, 2, 3], rpy_deg: [0, 0, 90]}\n"
      "frontend:\n  detector: harris\n  edge_points:\n    chain_step_px: 7\n"
      "carving: {max_points: 1000, inverse_cone_enabled: false}\n",
      "t.yaml");
  EXPECT_EQ(o.state_dir, "/tmp/x");
  EXPECT_EQ(o.server.max_clients, 100);
  EXPECT_EQ(o.server.socket_group, "video");
  EXPECT_FALSE(o.server.enabled);
  EXPECT_DOUBLE_EQ(o.snapshots.period_s, 2.5);
  EXPECT_EQ(o.snapshots.keep, 3);
  EXPECT_EQ(o.sources.replay.path, "/data/drive");
  EXPECT_EQ(o.sources.replay.rate, ReplayRate::kMax);
  EXPECT_EQ(o.sources.vehicle_from_camera.translation_m, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(o.frontend.detector, DetectorKind::kHarris);
  EXPECT_EQ(o.frontend.edge_points.chain_step_px, 7);
  EXPECT_EQ(o.carving.max_points, 1000U);
  EXPECT_FALSE(o.carving.inverse_cone_enabled);
  EXPECT_NE(ErrorOf("carving: {max_points: -5}\n").find("expected a non-negative integer"),
            std::string::npos);
}

TEST(ConfigTest, UnknownKeyIsRejectedWithLineAndSuggestion) {
  const std::string error = ErrorOf("server:\n  max_client: 80\n");
  EXPECT_NE(error.find("test.yaml:2:3: server.max_client: unknown key"), std::string::npos)
      << error;
  EXPECT_NE(error.find("did you mean 'max_clients'"), std::string::npos) << error;
  EXPECT_NE(ErrorOf("bogus_section: {a: 1}\n").find("test.yaml:1:1: bogus_section: unknown key"),
            std::string::npos);
}

TEST(ConfigTest, WrongTypesAreRejected) {
  EXPECT_NE(ErrorOf("server:\n  max_clients: many\n")
                .find("test.yaml:2:16: server.max_clients: expected an integer, got 'many'"),
            std::string::npos)
      << ErrorOf("server:\n  max_clients: many\n");
  EXPECT_NE(ErrorOf("snapshots:\n  keep: 2.5\n").find("expected an integer"), std::string::npos);
  EXPECT_NE(ErrorOf("server: 3\n").find("server: expected a mapping"), std::string::npos);
  EXPECT_NE(ErrorOf("sources:\n  replay:\n    rate: fast\n")
                .find("test.yaml:3:11: sources.replay.rate: expected one of realtime, max"),
            std::string::npos);
  EXPECT_NE(ErrorOf("server:\n  enabled: maybe\n").find("expected a boolean"), std::string::npos);
  EXPECT_NE(ErrorOf("sources:\n  vehicle_from_camera:\n    rpy_deg: 5\n").find("list of numbers"),
            std::string::npos);
}

TEST(ConfigTest, OutOfRangeValuesNameTheLineAndReason) {
  const std::string error = ErrorOf("server:\n  socket_group: x\n  max_clients: 3\n");
  EXPECT_NE(error.find("test.yaml:3:3: server.max_clients: max_clients must be in [64, 4096]"),
            std::string::npos)
      << error;
  // A module's own Check() is located too.
  const std::string frontend = ErrorOf("frontend:\n  edge_points:\n    blur_kernel_px: 4\n");
  EXPECT_NE(frontend.find("test.yaml:3:5: frontend.edge_points.blur_kernel_px:"), std::string::npos)
      << frontend;
  EXPECT_NE(ErrorOf("snapshots:\n  period_s: .nan\n").find("snapshots.period_s"),
            std::string::npos);
}

TEST(ConfigTest, CrossFieldCheckNamesAKey) {
  const std::string error = ErrorOf("sources:\n  frame_queue: 2\n  max_frame_lag: 3\n");
  EXPECT_NE(error.find("sources.max_frame_lag: max_frame_lag must be in [1, frame_queue]"),
            std::string::npos)
      << error;
}

TEST(ConfigTest, AllProblemsAreReportedTogether) {
  const std::string error = ErrorOf("server:\n  max_clientz: 1\nsnapshots:\n  keep: x\n");
  EXPECT_NE(error.find(":2:3:"), std::string::npos) << error;
  EXPECT_NE(error.find(":4:9:"), std::string::npos) << error;
}

TEST(ConfigTest, DuplicateKeysAndSyntaxErrorsAreRejected) {
  EXPECT_NE(ErrorOf("server:\n  max_clients: 64\n  max_clients: 65\n").find("duplicate key"),
            std::string::npos);
  EXPECT_NE(ErrorOf("server: [\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(ErrorOf("- a\n- b\n").find("must be a mapping"), std::string::npos);
}

// Fuzz finding #9 (docs/RELIABILITY.md): a string value that is not UTF-8
// was accepted, but EffectiveConfigYaml could not write it back unchanged.
TEST(ConfigTest, StringsThatAreNotUtf8AreRejectedWithLineAndKey) {
  const std::string error = ErrorOf("server:\n  socket_path: /tmp/a\xff.sock\n");
  EXPECT_NE(error.find("test.yaml:2:16: server.socket_path: the string is not valid UTF-8 "
                       "(byte 0xff at offset 6 of the value)"),
            std::string::npos)
      << error;
  EXPECT_EQ(error.find('\xff'), std::string::npos) << "the bad byte is echoed";
  // Nested sections, and every way of breaking UTF-8.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"\xc0\xaf", "0xc0"},          // overlong '/'
      {"\xe0\x80\xaf", "0xe0"},      // overlong, 3 bytes
      {"\xed\xa0\x80", "0xed"},      // surrogate U+D800
      {"\xf4\x90\x80\x80", "0xf4"},  // above U+10FFFF
      {"ab\x80", "0x80"},            // continuation byte alone
      {"\xe2\x82", "0xe2"},          // cut short at the end
      {"\xe2\x82x", "0xe2"},         // cut short by an ASCII byte
  };
  for (const auto& [bytes, first_bad] : cases) {
    const std::string e = ErrorOf("sources:\n  replay:\n    path: /d/" + bytes + "\n");
    EXPECT_NE(e.find("test.yaml:3:11: sources.replay.path: the string is not valid UTF-8 (byte " +
                     first_bad),
              std::string::npos)
        << e;
  }
  // Valid UTF-8 of every length is accepted and round-trips.
  const DaemonOptions o =
      ParseConfig("server:\n  socket_group: gr\xc3\xbcn\xe2\x82\xac\xf0\x9f\x9a\x97\n", "t.yaml");
  EXPECT_EQ(o.server.socket_group, "gr\xc3\xbcn\xe2\x82\xac\xf0\x9f\x9a\x97");
  const std::string text = EffectiveConfigYaml(o);
  EXPECT_EQ(ParseConfig(text, "effective").server.socket_group, o.server.socket_group);
  EXPECT_EQ(EffectiveConfigYaml(ParseConfig(text, "effective")), text);
}

TEST(ConfigTest, EffectiveConfigRoundTrips) {
  DaemonOptions o;
  o.server.max_clients = 77;
  o.snapshots.period_s = 0.25;
  o.sources.replay.path = "/a b/c";
  o.sources.replay.rate = ReplayRate::kMax;
  o.sources.vehicle_from_camera.rpy_deg = {1.5, -2, 3};
  o.frontend.klt.epsilon_px = 0.02;
  o.frontend.detector = DetectorKind::kFast;
  const std::string text = EffectiveConfigYaml(o);
  const DaemonOptions back = ParseConfig(text, "effective");
  EXPECT_EQ(EffectiveConfigYaml(back), text);
  EXPECT_EQ(back.server.max_clients, 77);
  EXPECT_EQ(back.sources.replay.path, "/a b/c");
  EXPECT_DOUBLE_EQ(back.frontend.klt.epsilon_px, 0.02);
  EXPECT_EQ(back.frontend.detector, DetectorKind::kFast);
  EXPECT_NE(text.find("max_clients: 77"), std::string::npos);
}

TEST(ConfigTest, EveryExampleConfigValidates) {
  const std::filesystem::path dir = std::filesystem::path(EDGECARVE_SOURCE_DIR) / "config";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    EXPECT_NO_THROW(LoadConfigFile(entry.path())) << entry.path();
  }
  EXPECT_GE(count, 2);
}

TEST(ConfigTest, MissingFileIsAnInputError) {
  EXPECT_THROW(LoadConfigFile("/nonexistent/edgecarved.yaml"), InputError);
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

// Data members of `struct name { ... };` in a header: statements ending in ';'
// at the struct's top level that are not functions.
int CountMembers(const std::string& header_path, const std::string& name) {
  std::ifstream in(header_path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::string code;
  for (std::size_t i = 0; i < text.size(); ++i) {  // strip // comments
    if (text.compare(i, 2, "//") == 0) {
      while (i < text.size() && text[i] != '\n') ++i;
    }
    if (i < text.size()) code += text[i];
  }
  const std::size_t start = code.find("struct " + name + " {");
  if (start == std::string::npos) return -1;
  int depth = 0;
  int members = 0;
  std::string statement;
  for (std::size_t i = code.find('{', start); i < code.size(); ++i) {
    const char c = code[i];
    if (c == '{') ++depth;
    if (c == '}' && --depth == 0) break;
    if (depth == 1 && c != '{') statement += c;
    if (depth == 1 && c == ';') {
      if (statement.find('(') == std::string::npos) ++members;
      statement.clear();
    }
  }
  return members;
}

// Keys of one section in the effective configuration.
int CountKeys(const std::string& section_path) {
  YAML::Node node = YAML::Load(EffectiveConfigYaml(DaemonOptions{}));
  std::size_t start = 0;
  while (start <= section_path.size()) {
    const std::size_t dot = section_path.find('.', start);
    node = node[section_path.substr(start, dot - start)];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return static_cast<int>(node.size());
}

// Guards against a module adding an option the configuration cannot set.
TEST(ConfigTest, SchemaCoversEveryModuleOption) {
  const std::string root = EDGECARVE_SOURCE_DIR;
  const std::string frontend = root + "/core/frontend/frontend_options.h";
  const std::string carving = root + "/core/carving/carver_options.h";
  const std::vector<std::tuple<std::string, std::string, std::string>> sections = {
      {frontend, "FrontendOptions", "frontend"},
      {frontend, "EdgePointOptions", "frontend.edge_points"},
      {frontend, "CornerOptions", "frontend.corners"},
      {frontend, "KltOptions", "frontend.klt"},
      {frontend, "TrackFilterOptions", "frontend.filters"},
      {frontend, "EstimationOptions", "frontend.estimation"},
      {carving, "CarverOptions", "carving"}};
  for (const auto& [header, name, section] : sections) {
    EXPECT_EQ(CountKeys(section), CountMembers(header, name))
        << name << " has options that daemon/config_schema.h does not list";
  }
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

TEST(ConfigTest, LiveSourcesParseAndValidate) {
  const DaemonOptions o = ParseConfig(
      "sources:\n"
      "  camera: {driver: aravis, fx: 700, fy: 700, cx: 320, cy: 240,\n"
      "           aravis: {camera: 127.0.0.1, width: 640, height: 480}}\n"
      "  gnss: {driver: nmea, origin: [45, 9, 100], nmea: {device: /dev/ttyUSB0, baud: 9600}}\n",
      "live.yaml");
  EXPECT_EQ(o.sources.camera.driver, CameraDriver::kAravis);
  EXPECT_EQ(o.sources.camera.Intrinsics().width, 640);
  EXPECT_EQ(o.sources.gnss.driver, GnssDriver::kNmea);
  EXPECT_EQ(o.sources.gnss.nmea.baud, 9600);
  // A live camera without intrinsics, and GNSS without an origin, are rejected.
  const std::string no_k = ErrorOf("sources:\n  camera:\n    driver: v4l2\n");
  EXPECT_NE(no_k.find("sources.camera"), std::string::npos) << no_k;
  const std::string no_origin = ErrorOf("sources:\n  gnss:\n    driver: gpsd\n");
  EXPECT_NE(no_origin.find("origin must be [lat_deg, lon_deg, alt_m]"), std::string::npos)
      << no_origin;
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

TEST(ConfigTest, CanOdometryFusionAndLogReplayParse) {
  const DaemonOptions o = ParseConfig(
      "sources:\n"
      "  camera: {driver: v4l2, fx: 500, fy: 500, cx: 320, cy: 240}\n"
      "  gnss: {driver: nmea_log, origin: [45, 9, 100], nmea_log: {path: /tmp/d.nmea}}\n"
      "  can:\n"
      "    driver: candump_log\n"
      "    candump_log: {path: /tmp/d.log, interface: can0}\n"
      "    odometry:\n"
      "      dbc_path: /tmp/v.dbc\n"
      "      vehicle_speed: {message: VehicleDynamics, signal: VehicleSpeed}\n"
      "      yaw_rate: {message: VehicleDynamics, signal: YawRate, scale: 0.5}\n"
      "  fusion: {output_rate_hz: 50, antenna_in_vehicle: [0.5, 0, 1.5], min_quality: dgps}\n"
      "  log_replay: {pace: false, log_start_ns: 5, anchor_realtime_ns: 7}\n",
      "live.yaml");
  EXPECT_EQ(o.sources.gnss.driver, GnssDriver::kNmeaLog);
  EXPECT_EQ(o.sources.gnss.nmea_log.path, "/tmp/d.nmea");
  EXPECT_EQ(o.sources.can.driver, CanDriver::kCandumpLog);
  EXPECT_EQ(o.sources.can.candump_log.interface, "can0");
  EXPECT_EQ(o.sources.can.odometry.yaw_rate.signal, "YawRate");
  EXPECT_DOUBLE_EQ(o.sources.can.odometry.yaw_rate.scale, 0.5);
  EXPECT_TRUE(o.sources.can.lenient_dbc);
  EXPECT_DOUBLE_EQ(o.sources.fusion.output_rate_hz, 50);
  EXPECT_DOUBLE_EQ(o.sources.fusion.antenna_in_vehicle.z(), 1.5);
  EXPECT_EQ(o.sources.fusion.min_quality, FixQuality::kDgps);
  EXPECT_FALSE(o.sources.log_replay.pace);
  EXPECT_EQ(o.sources.log_replay.anchor_realtime_ns, 7);
  // Round trip of the new sections.
  const std::string text = EffectiveConfigYaml(o);
  EXPECT_EQ(EffectiveConfigYaml(ParseConfig(text, "effective")), text);

  const std::string unknown =
      ErrorOf("sources:\n  can:\n    driver: socketcan\n    odometry:\n      vehicle_sped: {}\n");
  EXPECT_NE(unknown.find("test.yaml:5:7: sources.can.odometry.vehicle_sped: unknown key (did you "
                         "mean 'vehicle_speed'?)"),
            std::string::npos)
      << unknown;
  const std::string no_dbc = ErrorOf(
      "sources:\n  gnss: {origin: [45, 9, 100]}\n  can:\n    driver: socketcan\n"
      "    odometry:\n      vehicle_speed: {message: A, signal: B}\n");
  EXPECT_NE(no_dbc.find("test.yaml:4:5: sources.can.driver: odometry.dbc_path is empty"),
            std::string::npos)
      << no_dbc;
  EXPECT_NE(ErrorOf("sources:\n  fusion: {output_rate_hz: 10}\n")
                .find("test.yaml:2:12: sources.fusion.output_rate_hz"),
            std::string::npos)
      << ErrorOf("sources:\n  fusion: {output_rate_hz: 10}\n");
  EXPECT_NE(
      ErrorOf("sources:\n  fusion: {antenna_in_vehicle: [1, 2]}\n").find("expected 3 numbers"),
      std::string::npos);
  EXPECT_NE(ErrorOf("sources:\n  can:\n    driver: candump_log\n    odometry: {dbc_path: x.dbc, "
                    "vehicle_speed: {message: A, signal: B}}\n")
                .find("candump_log.path must name the log file"),
            std::string::npos);
  EXPECT_NE(ErrorOf("sources:\n  can:\n    driver: candump_log\n    candump_log: {path: x}\n"
                    "    odometry: {dbc_path: x.dbc, vehicle_speed: {message: A, signal: B}}\n")
                .find("for CAN poses too"),
            std::string::npos);
}

}  // namespace
}  // namespace edgecarve
