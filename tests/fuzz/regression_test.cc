// Replays every seed (corpus/<target>/) and every input a fuzzer once
// crashed on (regressions/<target>/) through the fuzz bodies: each must
// return or be rejected with InputError, and keep the parsed properties.
// Specific findings also get a test of the fixed behaviour below.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/common/error.h"
#include "core/common/time.h"
#include "core/mesh/ply.h"
#include "daemon/config.h"
#include "drivers/can/candump_log.h"
#include "drivers/gnss/gnss_stream.h"
#include "drivers/gnss/nmea.h"
#include "drivers/replay/oxts.h"
#include "tests/fuzz/fuzz_targets.h"

namespace edgecarve::fuzz {
namespace {

const std::vector<FuzzTarget>& Targets() {
  static const std::vector<FuzzTarget> targets = {
      {"oxts", FuzzOxts},
      {"timestamps", FuzzTimestamps},
      {"key_value", FuzzKeyValue},
      {"ply", FuzzPly},
      {"nmea", FuzzNmea},
      {"gpsd", FuzzGpsd},
      {"candump", FuzzCandump},
      {"dbc", FuzzDbc},
      {"can_decode", FuzzCanDecode},
      {"config", FuzzConfig},
      {"request", FuzzRequest},
  };
  return targets;
}

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::filesystem::path> InputsOf(const std::string& kind, const std::string& target) {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path dir = std::filesystem::path(EDGECARVE_FUZZ_DIR) / kind / target;
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

void ReplayAll(const std::string& kind, std::size_t* replayed) {
  for (const FuzzTarget& target : Targets()) {
    for (const auto& file : InputsOf(kind, target.name)) {
      const std::string data = ReadAll(file);
      SCOPED_TRACE(file.string());
      try {
        target.body(data);
      } catch (const std::exception& e) {
        ADD_FAILURE() << target.name << " on " << file << ": " << e.what();
      }
      ++*replayed;
    }
  }
}

TEST(FuzzCorpus, EverySeedIsHandled) {
  std::size_t replayed = 0;
  ReplayAll("corpus", &replayed);
  // Every target has seeds; a missing folder would silently test nothing.
  for (const FuzzTarget& target : Targets()) {
    EXPECT_FALSE(InputsOf("corpus", target.name).empty()) << "no seeds for " << target.name;
  }
  EXPECT_GE(replayed, Targets().size());
}

TEST(FuzzRegressions, EveryCrashInputIsHandled) {
  std::size_t replayed = 0;
  ReplayAll("regressions", &replayed);
  SUCCEED() << replayed << " crash inputs replayed";
}

// Findings, each with the behaviour its fix guarantees.

std::string OxtsLineWithStatus(const std::string& navstat) {
  return "49.0 8.4 110 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0.5 0.05 " + navstat + " 11 5 5 6";
}

TEST(FuzzFindings, OxtsStatusFieldOutsideIntIsRejected) {
  EXPECT_EQ(ParseOxtsLine(OxtsLineWithStatus("4"), "t:1").navstat, 4);
  EXPECT_THROW(ParseOxtsLine(OxtsLineWithStatus("3e113"), "t:1"), InputError);
  EXPECT_THROW(ParseOxtsLine(OxtsLineWithStatus("nan"), "t:1"), InputError);
  EXPECT_THROW(ParseOxtsLine(OxtsLineWithStatus("-inf"), "t:1"), InputError);
}

TEST(FuzzFindings, CalendarYearsBeyondInt64NanosecondsAreRejected) {
  EXPECT_FALSE(ParseCalendarTimestamp("4048-02-29 23:59:59.5"));
  EXPECT_FALSE(ParseCalendarTimestamp("2262-04-12 00:00:00"));
  EXPECT_FALSE(ParseCalendarTimestamp("1677-09-21 00:00:00"));
  const auto late = ParseCalendarTimestamp("2262-04-10 00:00:00");
  ASSERT_TRUE(late);
  EXPECT_EQ(FormatCalendarTimestamp(*late), "2262-04-10 00:00:00.000000000");
  const auto early = ParseCalendarTimestamp("1900-01-01 00:00:00.25");
  ASSERT_TRUE(early);
  EXPECT_EQ(*early, -2208988800LL * kNanosPerSecond + 250'000'000);
}

TEST(FuzzFindings, CandumpSecondsBeyondInt64NanosecondsAreRejected) {
  EXPECT_THROW(ParseCandumpLine("(13160100000.0) can0 123#00", "t:1"), InputError);
  EXPECT_THROW(ParseCandumpLine("(-5.0) can0 123#00", "t:1"), InputError);
  EXPECT_EQ(ParseCandumpLine("(9000000000.5) can0 123#00", "t:1").frame.time_ns,
            9'000'000'000LL * kNanosPerSecond + 500'000'000);
}

TEST(FuzzFindings, GpsdFieldsOfTheWrongTypeAreInputErrors) {
  const NmeaOptions sigmas;
  GnssFix fix;
  EXPECT_THROW(
      ParseGpsdReport(R"({"class":"TPV","mode":"unrecognized request"})", "t", sigmas, &fix),
      InputError);
  EXPECT_THROW(ParseGpsdReport(R"({"class":"TPV","mode":1e300})", "t", sigmas, &fix), InputError);
  EXPECT_THROW(ParseGpsdReport(R"({"class":"ERROR","message":5})", "t", sigmas, &fix), InputError);
  // nlohmann reports a number beyond double as out_of_range, not parse_error.
  EXPECT_THROW(
      ParseGpsdReport(R"({"class":"TPV","mode":2,"lat":22222222222E2222})", "t", sigmas, &fix),
      InputError);
  const std::string tpv =
      R"({"class":"TPV","mode":3,"lat":49,"lon":8,"time":"2024-05-01T12:00:00Z","status":)";
  EXPECT_THROW(ParseGpsdReport(tpv + "[2]}", "t", sigmas, &fix), InputError);
  ASSERT_TRUE(ParseGpsdReport(tpv + "2}", "t", sigmas, &fix));
  EXPECT_EQ(fix.quality, FixQuality::kDgps);
}

TEST(FuzzFindings, NmeaQualityOutsideIntIsCountedBad) {
  NmeaOptions options;
  options.require_checksum = false;
  options.date_from_clock = true;
  NmeaFixAssembler assembler(options);
  EXPECT_FALSE(
      assembler.AddLine("$GPGGA,123520,4807.038,N,01131.000,E,8.02243e+11,08,0.9,545.4,M,"
                        "46.9,M,,",
                        "t"));
  EXPECT_FALSE(
      assembler.AddLine("$GPGGA,123520,4807.038,N,01131.000,E,1,1e300,0.9,545.4,M,46.9,M,,", "t"));
  EXPECT_EQ(assembler.Counters().bad_sentences, 2u);
  const auto fix =
      assembler.AddLine("$GPGGA,123520,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,", "t");
  ASSERT_TRUE(fix);
  EXPECT_EQ(fix->satellites, 8);
}

std::string PlyWithFrame(const std::string& frame) {
  return "ply\nformat ascii 1.0\ncomment edgecarve frame " + frame +
         "\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
         "end_header\n1 2 3\n";
}

TEST(FuzzFindings, PlyFrameCommentReadsBackOnlyWhenWritable) {
  // UTF-8 frame names were read but refused by the writer (signed char).
  std::istringstream utf8(PlyWithFrame("ref\xc3\xa9"));
  PlyMetadata metadata;
  const TriangleMesh mesh = ReadPly(utf8, "t.ply", &metadata);
  EXPECT_EQ(metadata.frame, "ref\xc3\xa9");
  std::istringstream again(EncodePly(mesh, metadata));
  PlyMetadata again_metadata;
  EXPECT_EQ(ReadPly(again, "t2.ply", &again_metadata).vertices.size(), 1u);
  EXPECT_EQ(again_metadata.frame, metadata.frame);
  // Control bytes are malformed input, not a frame.
  std::istringstream control(PlyWithFrame(std::string("e\x01nu")));
  EXPECT_THROW(ReadPly(control, "t.ply"), InputError);
}

// Config finding #9 (docs/RELIABILITY.md): a string value that is not UTF-8
// was accepted but did not round-trip through EffectiveConfigYaml. Such
// values are now rejected with file:line:column and the key; UTF-8 ones must
// round-trip, which the fuzz body checks on every input.
TEST(FuzzFindings, ConfigStringsMustBeUtf8) {
  for (const char* name : {"socket_path_not_utf8.yaml", "replay_path_overlong_utf8.yaml",
                           "socket_group_surrogate.yaml"}) {
    const std::filesystem::path file =
        std::filesystem::path(EDGECARVE_FUZZ_DIR) / "regressions" / "config" / name;
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    try {
      ParseConfig(ReadAll(file), name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("the string is not valid UTF-8"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(ParseConfig("server:\n  socket_path: /tmp/ab\xff.sock\n", "t.yaml"), InputError);
  const DaemonOptions options =
      ParseConfig("server:\n  socket_path: /tmp/caf\xc3\xa9.sock\n", "t.yaml");
  EXPECT_EQ(options.server.socket_path, "/tmp/caf\xc3\xa9.sock");
  const std::string yaml = EffectiveConfigYaml(options);
  const DaemonOptions again = ParseConfig(yaml, "effective.yaml");
  EXPECT_EQ(again.server.socket_path, options.server.socket_path);
  EXPECT_EQ(EffectiveConfigYaml(again), yaml);
}

}  // namespace
}  // namespace edgecarve::fuzz
