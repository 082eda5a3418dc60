// CAN bus inputs: candump log lines, DBC databases, frame decoding.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/common/error.h"
#include "drivers/can/can_odometry.h"
#include "drivers/can/candump_log.h"
#include "drivers/can/dbc.h"
#include "tests/fuzz/fuzz_targets.h"
#include "tests/fuzz/lines.h"

namespace edgecarve::fuzz {
namespace {

void CheckFrame(const CanFrame& f) {
  Require(f.len <= (f.fd ? 64 : 8), "frame longer than its kind allows");
  Require(f.id <= (f.extended ? 0x1FFFFFFFu : 0x7FFu), "identifier out of range");
}

// Every decodable signal of the database on `data`, with the range a
// raw value of its width can take.
void DecodeAll(const DbcDatabase& db, const std::uint8_t* data, int len) {
  for (const DbcMessage& m : db.Messages()) {
    Require(db.Find(m.id, m.extended) != nullptr, "message not found by id");
    for (const DbcSignal& s : m.signals) {
      (void)db.CheckSignalUsable(s);
      if (s.length < 1 || s.length > 64 || !SignalFits(s, len)) continue;
      const std::int64_t raw = ExtractRaw(s, data);
      if (s.length < 64) {
        if (s.is_signed) {
          const std::int64_t half = std::int64_t{1} << (s.length - 1);
          Require(raw >= -half && raw < half, "signed raw value outside its width");
        } else {
          Require((static_cast<std::uint64_t>(raw) >> s.length) == 0,
                  "unsigned raw value outside its width");
        }
      }
      const double physical = DecodeSignal(s, data);
      std::uint8_t scratch[64] = {};
      if (std::isfinite(physical)) EncodeSignal(s, physical, scratch);
    }
  }
}

// A small synthetic bus description covering every quantity the odometry
// decoder maps, in both byte orders and with an FD message.
constexpr std::string_view kDecodeDbc = R"(VERSION ""
BO_ 256 Speeds: 8 ECU
 SG_ Speed : 0|16@1+ (0.01,0) [0|655.35] "km/h" X
 SG_ Yaw : 23|16@0- (0.01,0) [-327.68|327.67] "deg/s" X
BO_ 257 Wheels: 8 ECU
 SG_ FL : 7|16@0+ (0.01,0) [0|655.35] "km/h" X
 SG_ FR : 23|16@0+ (0.01,0) [0|655.35] "km/h" X
 SG_ RL : 32|16@1+ (0.001,0) [0|65.535] "m/s" X
 SG_ RR : 48|16@1+ (1,-100) [0|0] "mph" X
BO_ 2147484160 InsPos: 8 INS
 SG_ Lat : 0|32@1- (1e-07,0) [-90|90] "deg" X
 SG_ Lon : 32|32@1- (1e-07,0) [-180|180] "deg" X
BO_ 2147484161 InsAtt: 16 INS
 SG_ Alt : 0|32@1- (0.001,0) [0|0] "m" X
 SG_ Roll : 39|16@0- (0.01,0) [0|0] "deg" X
 SG_ Pitch : 55|16@0- (0.0001,0) [0|0] "rad" X
 SG_ Head : 64|64@1+ (1e-15,0) [0|0] "deg" X
)";

}  // namespace

void FuzzCandump(std::string_view data) {
  for (const std::string_view line : SplitLines(data)) {
    CandumpLine parsed;
    try {
      parsed = ParseCandumpLine(line, "fuzz:1");
    } catch (const InputError&) {
      continue;
    }
    const CanFrame& f = parsed.frame;
    CheckFrame(f);
    // What FormatCanFrame writes must parse back to the same frame.
    const CandumpLine again =
        ParseCandumpLine("(0.0) " + parsed.interface + " " + FormatCanFrame(f), "fuzz:format");
    const CanFrame& g = again.frame;
    Require(g.id == f.id && g.extended == f.extended && g.fd == f.fd && g.rtr == f.rtr,
            "frame header does not round-trip");
    if (!f.rtr) {
      Require(g.len == f.len && std::equal(f.data.begin(), f.data.begin() + f.len, g.data.begin()),
              "frame data does not round-trip");
    }
  }
  // The file reader skips what the line parser rejects.
  const std::string path = WriteScratchFile(data);
  CandumpLogReader reader(path);
  CandumpLine line;
  while (reader.Next(&line)) CheckFrame(line.frame);
  std::filesystem::remove(path);
}

void FuzzDbc(std::string_view data) {
  DbcDatabase db;
  try {
    db = DbcDatabase::Parse(data, "fuzz.dbc");
  } catch (const InputError&) {
    return;
  }
  // Decode with the input itself as frame bytes, and with all ones.
  std::uint8_t bytes[64] = {};
  std::copy_n(data.begin(), std::min<std::size_t>(data.size(), 64), bytes);
  DecodeAll(db, bytes, 64);
  std::fill(std::begin(bytes), std::end(bytes), 0xFF);
  DecodeAll(db, bytes, 64);
  for (const DbcMessage& m : db.Messages()) {
    Require(db.FindByName(m.name) != nullptr, "message not found by name");
  }
}

// Input: frames of [selector, flags, len, len data bytes]...
void FuzzCanDecode(std::string_view data) {
  CanOdometryOptions o;
  o.dbc_path = "fuzz.dbc";
  o.vehicle_speed = {"Speeds", "Speed"};
  o.yaw_rate = {"Speeds", "Yaw"};
  o.wheel_speed_fl = {"Wheels", "FL"};
  o.wheel_speed_fr = {"Wheels", "FR"};
  o.wheel_speed_rl = {"Wheels", "RL"};
  o.wheel_speed_rr = {"Wheels", "RR"};
  o.ins_latitude = {"InsPos", "Lat"};
  o.ins_longitude = {"InsPos", "Lon"};
  o.ins_altitude = {"InsAtt", "Alt"};
  o.ins_roll = {"InsAtt", "Roll"};
  o.ins_pitch = {"InsAtt", "Pitch"};
  o.ins_yaw = {"InsAtt", "Head"};
  CanOdometryDecoder decoder(DbcDatabase::Parse(kDecodeDbc, "fuzz.dbc"), o);
  static constexpr std::uint32_t kIds[] = {256, 257, 512, 513, 0x7FF};
  TimestampNs t = 0;
  std::size_t i = 0;
  while (i + 3 <= data.size()) {
    CanFrame f;
    const auto selector = static_cast<std::uint8_t>(data[i]);
    const auto flags = static_cast<std::uint8_t>(data[i + 1]);
    f.id = kIds[selector % 5];
    f.extended = f.id == 512 || f.id == 513 || (selector & 0x80) != 0;
    f.rtr = (flags & 1) != 0;
    f.fd = (flags & 2) != 0;
    f.len = static_cast<std::uint8_t>(static_cast<std::uint8_t>(data[i + 2]) % (f.fd ? 65 : 9));
    i += 3;
    const std::size_t n = std::min<std::size_t>(f.len, data.size() - i);
    std::copy_n(data.begin() + static_cast<std::ptrdiff_t>(i), n, f.data.begin());
    i += n;
    // Time steps by the flags' high bits so field ages vary.
    t += static_cast<TimestampNs>(flags >> 2) * 5'000'000;
    f.time_ns = t;
    const CanDecoded d = decoder.Decode(f);
    if (d.odometry) {
      Require(d.odometry->time_ns == t, "odometry time");
      Require(std::isfinite(d.odometry->speed_mps) || std::isfinite(d.odometry->yaw_rate_radps),
              "odometry without a value");
    }
    if (d.ins) {
      Require(std::isfinite(d.ins->latitude_deg) && std::isfinite(d.ins->longitude_deg),
              "INS position not finite");
    }
  }
  const CanDecoderCounters& c = decoder.Counters();
  Require(c.unknown_ids <= c.frames, "more unknown ids than frames");
}

}  // namespace edgecarve::fuzz
