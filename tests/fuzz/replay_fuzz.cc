// KITTI raw text inputs: OXTS records, timestamps.txt, calibration files.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/common/error.h"
#include "core/common/time.h"
#include "drivers/replay/key_value_file.h"
#include "drivers/replay/oxts.h"
#include "drivers/replay/timestamps_file.h"
#include "tests/fuzz/fuzz_targets.h"

namespace edgecarve::fuzz {
namespace {

bool SameDouble(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

void FuzzOxts(std::string_view data) {
  OxtsRecord record;
  try {
    record = ParseOxtsLine(data, "fuzz:1");
  } catch (const InputError&) {
    return;
  }
  const auto fields = record.AsFields();
  for (int i = 0; i < 6; ++i) Require(std::isfinite(fields[i]), "pose field not finite");
  Require(std::abs(record.lat_deg) <= 90 && std::abs(record.lon_deg) <= 180, "lat/lon range");
  // What the generator writes must read back bit for bit.
  const OxtsRecord again = ParseOxtsLine(FormatOxtsLine(record), "fuzz:formatted");
  const auto again_fields = again.AsFields();
  for (std::size_t i = 0; i < fields.size(); ++i) {
    Require(SameDouble(fields[i], again_fields[i]),
            "OXTS field " + std::to_string(i + 1) + " does not round-trip");
  }
}

void FuzzTimestamps(std::string_view data) {
  // The line parser directly (also used by gpsd), then the file reader.
  if (const auto t = ParseCalendarTimestamp(data)) {
    const std::string formatted = FormatCalendarTimestamp(*t);
    const auto again = ParseCalendarTimestamp(formatted);
    Require(again && *again == *t, "timestamp '" + formatted + "' does not round-trip");
  }
  const std::string path = WriteScratchFile(data);
  std::vector<TimestampNs> times;
  try {
    times = ReadTimestampsFile(path);
  } catch (const InputError&) {
    std::filesystem::remove(path);
    return;
  }
  Require(!times.empty(), "empty timestamp list accepted");
  for (std::size_t i = 1; i < times.size(); ++i) {
    Require(times[i] >= times[i - 1], "timestamps go backwards");
  }
  WriteTimestampsFile(path, times);
  Require(ReadTimestampsFile(path) == times, "timestamps file does not round-trip");
  std::filesystem::remove(path);
}

void FuzzKeyValue(std::string_view data) {
  const std::string path = WriteScratchFile(data);
  try {
    const KeyValueFile file = KeyValueFile::Read(path);
    std::filesystem::remove(path);
    // The accessors the KITTI readers call, on the keys they use.
    for (const char* key : {"K_00", "R", "T", "P_rect_00", "R_rect_00", "S_00", "D_00"}) {
      try {
        if (!file.Has(key)) continue;
        (void)file.Matrix3(key);
      } catch (const InputError&) {
      }
      try {
        (void)file.Vector3(key);
      } catch (const InputError&) {
      }
      try {
        (void)file.Matrix3x4(key);
      } catch (const InputError&) {
      }
      try {
        const auto n = file.Numbers(key, 5);
        Require(n.size() == 5, "Numbers returned the wrong count");
      } catch (const InputError&) {
      }
    }
  } catch (const InputError&) {
    std::filesystem::remove(path);
  }
}

}  // namespace edgecarve::fuzz
