#include "daemon/config.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <vector>

#include "core/common/error.h"
#include "drivers/replay/replay_backend.h"
#include "tests/common/backend_support.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

const ReplayOptions& Replay(const DaemonOptions& o) {
  return o.sources.drives.Get<ReplayOptions>("replay");
}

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
  EXPECT_NO_THROW(options.Check());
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
  EXPECT_EQ(Replay(o).path, "/data/drive");
  EXPECT_EQ(Replay(o).rate, ReplayRate::kMax);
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
  EXPECT_NE(error.find("test.yaml:3:3: server.max_clients: must be in [64, 4096], got 3"),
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
  EXPECT_NE(error.find("test.yaml:3:3: sources.max_frame_lag: must be in [1, frame_queue] "
                       "(frame_queue is 2), got 3"),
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
  o.sources.drives.Get<ReplayOptions>("replay").path = "/a b/c";
  o.sources.drives.Get<ReplayOptions>("replay").rate = ReplayRate::kMax;
  o.sources.vehicle_from_camera.rpy_deg = {1.5, -2, 3};
  o.frontend.klt.epsilon_px = 0.02;
  o.frontend.detector = DetectorKind::kFast;
  const std::string text = EffectiveConfigYaml(o);
  const DaemonOptions back = ParseConfig(text, "effective");
  EXPECT_EQ(EffectiveConfigYaml(back), text);
  EXPECT_EQ(back.server.max_clients, 77);
  EXPECT_EQ(Replay(back).path, "/a b/c");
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
    std::ifstream in(entry.path());
    const std::string text{std::istreambuf_iterator<char>(in), {}};
    if (!testing::UnbuiltBackends(text).empty()) continue;  // for a build with that backend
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

// `text` without its // and /* */ comments; string and character literals
// are kept whole, so a "//" inside a default value is not taken for a comment.
std::string WithoutComments(const std::string& text) {
  std::string code;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "//") == 0) {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (text.compare(i, 2, "/*") == 0) {
      i = std::min(text.find("*/", i + 2), text.size() - 2) + 1;
      continue;
    } else if (text[i] == '"') {
      const std::size_t start = i;
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\') ++i;
      }
      code += text.substr(start, i - start);
    }
    if (i < text.size()) code += text[i];
  }
  return code;
}

// The trailing identifier of a declarator such as "const int* name".
std::string DeclaredName(const std::string& declarator) {
  std::size_t end = declarator.size();
  while (end > 0 && !(std::isalnum(static_cast<unsigned char>(declarator[end - 1])) ||
                      declarator[end - 1] == '_')) {
    --end;
  }
  std::size_t begin = end;
  while (begin > 0 && (std::isalnum(static_cast<unsigned char>(declarator[begin - 1])) ||
                       declarator[begin - 1] == '_')) {
    --begin;
  }
  return declarator.substr(begin, end - begin);
}

// Names of the data members one top-level statement of a struct declares:
// none for a function, a type or a static; every declarator of
// `double fx = 0.0, fy = 0.0;`. Commas inside (), [], {} or <> (templates,
// initialisers) do not separate declarators.
std::vector<std::string> DeclaredMembers(const std::string& statement) {
  std::string text =
      statement.substr(std::min(statement.find_first_not_of(" \t\n"), statement.size()));
  for (const char* access : {"public:", "private:", "protected:"}) {
    if (text.rfind(access, 0) == 0) text.erase(0, std::string(access).size());
  }
  text.erase(0, std::min(text.find_first_not_of(" \t\n"), text.size()));
  for (const char* skip :
       {"using ", "static ", "friend ", "enum ", "struct ", "class ", "template", "typedef "}) {
    if (text.rfind(skip, 0) == 0) return {};
  }
  std::vector<std::string> names;
  std::string declarator;  // up to its initialiser
  bool in_initializer = false;
  int nesting = 0;
  for (const char c : text + ",") {
    // Angle brackets nest only in the type: in an initialiser they are
    // shifts or comparisons (`64LL << 20`).
    const bool angle_bracket = !in_initializer && (c == '<' || c == '>');
    if (c == '(' || c == '[' || c == '{' || (angle_bracket && c == '<')) {
      // A parenthesis before any initialiser makes the statement a function.
      if (c == '(' && nesting == 0 && !in_initializer) return {};
      if (nesting == 0 && c != '<') in_initializer = true;
      ++nesting;
    } else if (c == ')' || c == ']' || c == '}' || (angle_bracket && c == '>')) {
      --nesting;
    } else if (c == '=' && nesting == 0) {
      in_initializer = true;
    } else if (c == ',' && nesting == 0) {
      if (const std::string name = DeclaredName(declarator); !name.empty()) names.push_back(name);
      declarator.clear();
      in_initializer = false;
      continue;
    }
    if (!in_initializer) declarator += c;
  }
  return names;
}

// Data members of `struct name { ... };` in a header, in declaration order.
std::vector<std::string> MemberNames(const std::string& header_path, const std::string& name) {
  std::ifstream in(header_path);
  const std::string code = WithoutComments({std::istreambuf_iterator<char>(in), {}});
  const std::size_t start = code.find("struct " + name + " {");
  if (start == std::string::npos) return {"<struct " + name + " not found in " + header_path + ">"};
  std::vector<std::string> members;
  int depth = 0;
  std::string statement;
  for (std::size_t i = code.find('{', start); i < code.size(); ++i) {
    const char c = code[i];
    if (c == '{') ++depth;
    if (c == '}' && --depth == 0) break;
    if (!(depth == 1 && c == '{')) statement += c;  // all but the struct's own brace
    if (depth == 1 && c == ';') {
      statement.pop_back();
      for (auto& member : DeclaredMembers(statement)) members.push_back(std::move(member));
      statement.clear();
    } else if (depth == 1 && c == '}') {
      // The end of an inline function body, which no ';' follows.
      const std::string head = statement.substr(0, statement.find('{'));
      if (head.find('(') != std::string::npos && head.find('=') == std::string::npos) {
        statement.clear();
      }
    }
  }
  return members;
}

// Keys of one section ("a.b") of the effective configuration.
std::vector<std::string> SectionKeys(const std::string& section_path) {
  YAML::Node node = YAML::Load(EffectiveConfigYaml(DaemonOptions{}));
  std::size_t start = 0;
  while (!section_path.empty() && start <= section_path.size()) {
    const std::size_t dot = section_path.find('.', start);
    node = node[section_path.substr(start, dot - start)];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  std::vector<std::string> keys;
  if (!node.IsMap()) return {"<no section " + section_path + ">"};
  for (const auto& entry : node) keys.push_back(entry.first.Scalar());
  return keys;
}

// Every map of the effective configuration, as "a.b" paths ("" = the root).
void CollectSections(const YAML::Node& node, const std::string& path,
                     std::vector<std::string>& out) {
  out.push_back(path);
  for (const auto& entry : node) {
    if (entry.second.IsMap()) {
      CollectSections(entry.second, (path.empty() ? "" : path + ".") + entry.first.Scalar(), out);
    }
  }
}

std::string Joined(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

// Guards against an option the configuration cannot set: compares the member
// names of every options struct the schema visits with the keys of its
// section (keys are the field names), so a renamed or missing key fails too,
// not only a different count.
TEST(ConfigTest, SchemaCoversEveryModuleOption) {
  const std::string root = std::string(EDGECARVE_SOURCE_DIR) + "/";
  const std::string frontend = root + "core/frontend/frontend_options.h";
  const std::string carving = root + "core/carving/carver_options.h";
  const std::string daemon = root + "daemon/options.h";
  const std::string can = root + "drivers/can/can_odometry.h";
  const std::string logs = root + "drivers/fusion/log_replay.h";
  const std::string gnss = root + "drivers/gnss/gnss_stream.h";
  struct Section {
    std::string header;
    std::string name;
    std::string path;
    // Members that deliberately have no key, each with the reason.
    std::vector<std::string> not_configurable;
    // Keys that are sections of registered backends, not members.
    std::vector<std::string> backend_keys = {};
  };
  const BackendRegistry& registry = BuiltInBackends();
  auto names = [](const auto& backends) {
    std::vector<std::string> out;
    for (const auto& b : backends) out.push_back(b.info.name);
    return out;
  };
  std::vector<Section> sections = {
      {daemon, "DaemonOptions", "", {}},
      {daemon, "LogOptions", "log", {}},
      {daemon, "ServerOptions", "server", {}},
      {daemon, "SnapshotOptions", "snapshots", {}},
      {daemon, "MapOptions", "map", {}},
      // `drives` and `backends` are one section per registered backend.
      {daemon, "SourceOptions", "sources", {"drives"}, names(registry.Drives())},
      {daemon, "LiveCameraOptions", "sources.camera", {"backends"}, names(registry.Cameras())},
      {daemon, "LiveGnssOptions", "sources.gnss", {"backends"}, names(registry.Gnss())},
      {daemon, "LiveCanOptions", "sources.can", {"backends"}, names(registry.Can())},
      {can, "CanOdometryOptions", "sources.can.odometry", {}},
      // The anchor is sources.gnss.origin, shared with the GNSS-only poses.
      {root + "drivers/fusion/fusion_filter.h", "FusionOptions", "sources.fusion", {"origin"}},
      {daemon, "LogReplayOptions", "sources.log_replay", {}},
      {daemon, "ExtrinsicOptions", "sources.vehicle_from_camera", {}},
      {daemon, "BudgetOptions", "budget", {}},
      {daemon, "DebugOptions", "debug", {}},
      {daemon, "RecordOptions", "record", {}},
      {frontend, "FrontendOptions", "frontend", {}},
      {frontend, "EdgePointOptions", "frontend.edge_points", {}},
      {frontend, "CornerOptions", "frontend.corners", {}},
      {frontend, "KltOptions", "frontend.klt", {}},
      {frontend, "TrackFilterOptions", "frontend.filters", {}},
      {frontend, "EstimationOptions", "frontend.estimation", {}},
      {carving, "CarverOptions", "carving", {}}};
  // The backends of this build, each in its section. The formats a camera
  // negotiates and its reconnect back-off, and the NMEA sentence options
  // (checksums, dates, sigma by fix quality) keep the driver defaults.
  const std::vector<std::pair<bool, Section>> backend_sections = {
      {registry.FindDrive("replay") != nullptr,
       {root + "drivers/replay/replay_backend.h", "ReplayOptions", "sources.replay", {}}},
      {registry.FindCamera("v4l2") != nullptr,
       {root + "drivers/v4l2/v4l2_camera.h",
        "V4l2Options",
        "sources.camera.v4l2",
        {"preferred_formats", "reconnect"}}},
      {registry.FindCamera("aravis") != nullptr,
       {root + "drivers/aravis/aravis_camera.h",
        "AravisOptions",
        "sources.camera.aravis",
        {"preferred_formats", "reconnect"}}},
      {registry.FindGnss("gpsd") != nullptr,
       {gnss, "GpsdOptions", "sources.gnss.gpsd", {"quality_sigmas"}}},
      {registry.FindGnss("nmea") != nullptr,
       {gnss, "NmeaSerialOptions", "sources.gnss.nmea", {"nmea"}}},
      {registry.FindGnss("nmea_log") != nullptr,
       {logs, "LogFileOptions", "sources.gnss.nmea_log", {}}},
      {registry.FindCan("socketcan") != nullptr,
       {root + "drivers/can/can_input.h", "SocketCanOptions", "sources.can.socketcan", {}}},
      {registry.FindCan("candump_log") != nullptr,
       {logs, "LogFileOptions", "sources.can.candump_log", {}}}};
  for (const auto& [built, section] : backend_sections) {
    if (built) sections.push_back(section);
  }
  for (const char* signal : {"vehicle_speed", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl",
                             "wheel_speed_rr", "yaw_rate", "ins_latitude", "ins_longitude",
                             "ins_altitude", "ins_roll", "ins_pitch", "ins_yaw"}) {
    sections.push_back(
        {can, "CanSignalMapping", std::string("sources.can.odometry.") + signal, {}});
  }

  for (const auto& section : sections) {
    std::vector<std::string> members = MemberNames(section.header, section.name);
    for (const auto& skipped : section.not_configurable) {
      const auto it = std::find(members.begin(), members.end(), skipped);
      EXPECT_NE(it, members.end()) << section.name << "::" << skipped << " no longer exists";
      if (it != members.end()) members.erase(it);
    }
    members.insert(members.end(), section.backend_keys.begin(), section.backend_keys.end());
    std::vector<std::string> keys = SectionKeys(section.path);
    std::sort(members.begin(), members.end());
    std::sort(keys.begin(), keys.end());
    std::vector<std::string> without_key;
    std::vector<std::string> without_member;
    std::set_difference(members.begin(), members.end(), keys.begin(), keys.end(),
                        std::back_inserter(without_key));
    std::set_difference(keys.begin(), keys.end(), members.begin(), members.end(),
                        std::back_inserter(without_member));
    EXPECT_TRUE(without_key.empty())
        << section.name << " (" << section.header << ") has members without a key in section '"
        << section.path << "' of daemon/config_schema.h: " << Joined(without_key);
    EXPECT_TRUE(without_member.empty())
        << "section '" << section.path << "' has keys that " << section.name
        << " does not declare: " << Joined(without_member);
  }

  // Every section of the configuration is one of the above, so a struct added
  // to the schema cannot escape this check.
  std::vector<std::string> all;
  CollectSections(YAML::Load(EffectiveConfigYaml(DaemonOptions{})), "", all);
  for (const auto& path : all) {
    const bool checked = std::any_of(sections.begin(), sections.end(),
                                     [&](const Section& s) { return s.path == path; });
    EXPECT_TRUE(checked) << "section '" << path << "' is not compared with its options struct";
  }
}

// The member parser itself, on the declarations it must not miscount.
TEST(ConfigTest, MemberParserCountsEveryDeclarator) {
  testing::TempDir dir;
  const std::string header = (dir.path() / "options.h").string();
  std::ofstream(header) << "struct Other { int x; };\n"
                           "struct Sample {\n"
                           "  // int commented_out = 1;\n"
                           "  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // pixels\n"
                           "  std::map<std::string, int> by_name = {{\"a//b\", 1}, {\"c\", 2}};\n"
                           "  std::vector<double> list{0.0, 1.0};\n"
                           "  double grid[9] = {1, 2};\n"
                           "  CanSignalMapping a, b;\n"
                           "  std::uint64_t big = std::uint64_t{5'000'000};\n"
                           "  std::int64_t shifted = 64LL << 20, compared = 1 < 2;\n"
                           "  double computed = std::sqrt(2.0);\n"
                           "  /* int block_comment; */\n"
                           "  static constexpr int kConstant = 3;\n"
                           "  struct Nested { int inner; };\n"
                           "  std::string Check() const;\n"
                           "  PinholeIntrinsics Intrinsics() const { return {}; }\n"
                           "};\n";
  EXPECT_EQ(Joined(MemberNames(header, "Sample")),
            "fx, fy, cx, cy, by_name, list, grid, a, b, big, shifted, compared, computed");
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

// Skips unless this build has every named backend.
#define REQUIRE_BACKENDS(condition) \
  if (!(condition)) GTEST_SKIP() << "a backend of this test is not built: " #condition

TEST(ConfigTest, LiveSourcesParseAndValidate) {
  const BackendRegistry& r = BuiltInBackends();
  REQUIRE_BACKENDS(r.FindCamera("aravis") && r.FindCamera("v4l2") && r.FindGnss("nmea") &&
                   r.FindGnss("gpsd"));
  const DaemonOptions o = ParseConfig(
      "sources:\n"
      "  camera: {driver: aravis, fx: 700, fy: 700, cx: 320, cy: 240,\n"
      "           aravis: {camera: 127.0.0.1, width: 640, height: 480}}\n"
      "  gnss: {driver: nmea, origin: [45, 9, 100], nmea: {device: /dev/ttyUSB0, baud: 9600}}\n",
      "live.yaml");
  EXPECT_EQ(o.sources.camera.driver, "aravis");
  EXPECT_EQ(o.sources.camera.Intrinsics().width, 640);
  EXPECT_EQ(o.sources.gnss.driver, "nmea");
  EXPECT_EQ(o.sources.gnss.backends.Get<NmeaSerialOptions>("nmea").baud, 9600);
  // A live camera without intrinsics is rejected; GNSS without an origin is
  // anchored at its first fix, CAN odometry alone needs the origin.
  const std::string no_k = ErrorOf("sources:\n  camera:\n    driver: v4l2\n");
  EXPECT_NE(no_k.find("sources.camera"), std::string::npos) << no_k;
  EXPECT_TRUE(ParseConfig("sources:\n  gnss:\n    driver: gpsd\n", "gnss.yaml")
                  .sources.gnss.origin.empty());
  const std::string bad_origin =
      ErrorOf("sources:\n  gnss:\n    driver: gpsd\n    origin: [45, 9]\n");
  EXPECT_NE(bad_origin.find("sources.gnss.origin: must be [lat_deg, lon_deg, alt_m]"),
            std::string::npos)
      << bad_origin;
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

TEST(ConfigTest, CanOdometryFusionAndLogReplayParse) {
  const BackendRegistry& r = BuiltInBackends();
  REQUIRE_BACKENDS(r.FindCamera("v4l2") && r.FindGnss("nmea_log") && r.FindCan("candump_log") &&
                   r.FindCan("socketcan"));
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
  EXPECT_EQ(o.sources.gnss.driver, "nmea_log");
  EXPECT_EQ(o.sources.gnss.backends.Get<LogFileOptions>("nmea_log").path, "/tmp/d.nmea");
  EXPECT_EQ(o.sources.can.driver, "candump_log");
  EXPECT_EQ(o.sources.can.backends.Get<LogFileOptions>("candump_log").interface, "can0");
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
  EXPECT_NE(no_dbc.find("test.yaml:5:5: sources.can.odometry.dbc_path: must name the DBC file, "
                        "got \"\""),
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
                .find("test.yaml:2:3: sources.can.candump_log.path: must name the log file"),
            std::string::npos);
  EXPECT_NE(ErrorOf("sources:\n  can:\n    driver: candump_log\n    candump_log: {path: x}\n"
                    "    odometry: {dbc_path: x.dbc, vehicle_speed: {message: A, signal: B}}\n")
                .find("for CAN poses without GNSS"),
            std::string::npos);
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

// Each check reports the key it is about, from the error alone: the fusion
// check used to fold sixteen fields into one message, and finding the key
// meant parsing the section again without each key in turn.
TEST(ConfigTest, FailedChecksNameTheirKeyAndValue) {
  EXPECT_NE(ErrorOf("sources:\n  fusion:\n    output_rate_hz: 100\n    gate_chi2: 0\n"
                    "    speed_noise_mps: 0.5\n")
                .find("test.yaml:4:5: sources.fusion.gate_chi2: must be > 0, got 0"),
            std::string::npos)
      << ErrorOf("sources:\n  fusion:\n    gate_chi2: 0\n");
  EXPECT_NE(ErrorOf("frontend:\n  klt: {window_px: 4}\n")
                .find("test.yaml:2:9: frontend.klt.window_px: must be odd and >= 3, got 4"),
            std::string::npos)
      << ErrorOf("frontend:\n  klt: {window_px: 4}\n");
  // A rule broken by a default the file leaves out is placed at the nearest
  // section the file has.
  EXPECT_NE(ErrorOf("carving:\n  max_ray_length_m: 100\n")
                .find("test.yaml:1:1: carving.steiner_radius_m: must be >= max_ray_length_m + "
                      "steiner_step_m, got 60"),
            std::string::npos)
      << ErrorOf("carving:\n  max_ray_length_m: 100\n");
  if (BuiltInBackends().FindDrive("replay") != nullptr) {
    EXPECT_NE(ErrorOf("sources:\n  replay:\n    camera_index: 7\n")
                  .find("test.yaml:3:5: sources.replay.camera_index: must be in [0, 3], got 7"),
              std::string::npos)
        << ErrorOf("sources:\n  replay:\n    camera_index: 7\n");
  }
  if (BuiltInBackends().FindCamera("v4l2") != nullptr) {
    const std::string e = ErrorOf(
        "sources:\n  camera:\n    driver: v4l2\n    fx: 500\n    fy: 500\n"
        "    v4l2: {width: 0}\n");
    EXPECT_NE(e.find("test.yaml:6:12: sources.camera.v4l2.width:"), std::string::npos) << e;
  }
}

TEST(ConfigTest, DriversAreTheRegisteredBackends) {
  const BackendRegistry& r = BuiltInBackends();
  const std::string e = ErrorOf("sources:\n  gnss: {driver: no_such_receiver}\n");
  std::string expected = "sources.gnss.driver: expected one of none";
  for (const GnssBackend& b : r.Gnss()) expected += ", " + b.info.name;
  EXPECT_NE(e.find(expected + ", got 'no_such_receiver'"), std::string::npos) << e;
  // Each registered name selects, and has its section (unchecked here: a
  // selected CAN input needs its odometry mapping too).
  for (const CanBackend& b : r.Can()) {
    DaemonOptions o;
    ApplyConfigOverride(o, "sources.can.driver", b.info.name, "t");
    EXPECT_EQ(o.sources.can.driver, b.info.name);
    EXPECT_NE(o.sources.can.backends.Find(b.info.name), nullptr);
  }
}

TEST(ConfigTest, CommandLineOverridesGoThroughTheSchema) {
  if (BuiltInBackends().FindDrive("replay") == nullptr) GTEST_SKIP() << "built without replay";
  DaemonOptions o;
  EXPECT_EQ(o.sources.SelectedDrive(), nullptr);
  ApplyConfigOverride(o, "sources.replay.path", "/data/drive", "--replay");
  ApplyConfigOverride(o, "sources.replay.rate", "max", "--rate");
  EXPECT_EQ(Replay(o).path, "/data/drive");
  EXPECT_EQ(Replay(o).rate, ReplayRate::kMax);
  ASSERT_NE(o.sources.SelectedDrive(), nullptr);
  EXPECT_EQ(o.sources.SelectedDrive()->info.name, "replay");
  try {
    ApplyConfigOverride(o, "sources.replay.rate", "fast", "--rate");
    ADD_FAILURE() << "a bad rate was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(
        std::string(e.what()).find("--rate: sources.replay.rate: expected one of realtime, max"),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace edgecarve
