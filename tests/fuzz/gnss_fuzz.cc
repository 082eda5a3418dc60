// GNSS receivers: NMEA 0183 sentences and gpsd JSON reports.
#include <cmath>
#include <string>

#include "core/common/error.h"
#include "drivers/gnss/gnss_stream.h"
#include "drivers/gnss/nmea.h"
#include "tests/fuzz/fuzz_targets.h"
#include "tests/fuzz/lines.h"

namespace edgecarve::fuzz {
namespace {

void CheckFix(const GnssFix& fix, const char* source) {
  const std::string what = std::string(source) + " fix ";
  Require(std::isfinite(fix.latitude_deg) && std::abs(fix.latitude_deg) <= 90, what + "latitude");
  Require(std::isfinite(fix.longitude_deg) && std::abs(fix.longitude_deg) <= 180,
          what + "longitude");
  const int q = static_cast<int>(fix.quality);
  Require(q >= 0 && q <= 8, what + "quality");
}

}  // namespace

void FuzzNmea(std::string_view data) {
  // A checksum is a barrier the fuzzer rarely passes, so lines without one
  // also go, with a correct one appended, to an assembler that demands it.
  NmeaOptions lax;
  lax.require_checksum = false;
  NmeaFixAssembler lax_assembler(lax);
  NmeaFixAssembler strict_assembler;
  NmeaOptions clock_dated;
  clock_dated.date_from_clock = true;
  NmeaFixAssembler clock_assembler(clock_dated);
  for (const std::string_view line : SplitLines(data)) {
    try {
      const NmeaSentence s = SplitNmea(line, "fuzz", /*require_checksum=*/false);
      Require(!s.type.empty() || !s.talker.empty(), "empty address field accepted");
    } catch (const InputError&) {
    }
    if (const auto fix = lax_assembler.AddLine(line, "fuzz")) CheckFix(*fix, "NMEA");
    if (!line.empty() && line[0] == '$' && line.find('*') == std::string_view::npos) {
      std::string_view body = line.substr(1);
      while (!body.empty() && body.back() == '\r') body.remove_suffix(1);
      const std::string framed = NmeaWithChecksum(body);
      if (const auto fix = strict_assembler.AddLine(framed, "fuzz")) CheckFix(*fix, "NMEA");
      if (const auto fix = clock_assembler.AddLine(framed, "fuzz")) CheckFix(*fix, "NMEA");
    }
  }
}

void FuzzGpsd(std::string_view data) {
  const NmeaOptions sigmas;
  for (const std::string_view line : SplitLines(data)) {
    GnssFix fix;
    try {
      if (ParseGpsdReport(std::string(line), "fuzz", sigmas, &fix)) CheckFix(fix, "gpsd");
    } catch (const InputError&) {
    }
  }
}

}  // namespace edgecarve::fuzz
