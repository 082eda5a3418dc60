// Maps DBC signals to odometry quantities: vehicle speed (or wheel speeds),
// yaw rate, and optionally a full INS solution as GNSS/INS units send it on
// CAN. Values come out in SI units (m/s, rad/s, rad, m; lat/lon in degrees):
// the scale is derived from the signal's DBC unit unless configured.
//
// Threading: a decoder belongs to the thread that feeds it frames.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>

#include "drivers/can/can_frame.h"
#include "drivers/can/dbc.h"

namespace edgecarve {

struct CanSignalMapping {
  std::string message;  // DBC message name
  std::string signal;   // DBC signal name; empty = not mapped
  // Multiplies the physical value to reach the SI unit; 0 = derive it from
  // the DBC unit ("km/h", "m/s", "mph", "deg/s", "rad/s", "deg", "rad", "m", ...).
  double scale = 0.0;

  bool Mapped() const { return !signal.empty(); }
};

struct CanOdometryOptions {
  std::string dbc_path;            // DBC file describing the bus
  CanSignalMapping vehicle_speed;  // -> m/s
  // Wheel speeds -> m/s; when any is mapped and vehicle_speed is not, speed
  // is the mean of the mapped wheels (use the rear pair on front-steered cars).
  CanSignalMapping wheel_speed_fl, wheel_speed_fr, wheel_speed_rl, wheel_speed_rr;
  CanSignalMapping yaw_rate;                 // -> rad/s
  bool yaw_rate_clockwise_positive = false;  // many vehicles report right turns positive
  // Optional INS solution: lat/lon -> deg, altitude -> m (ellipsoidal),
  // roll/pitch/yaw -> rad (yaw 0 = east, counter-clockwise, as OXTS).
  CanSignalMapping ins_latitude, ins_longitude, ins_altitude, ins_roll, ins_pitch, ins_yaw;
  // Fields of one INS solution travel in several frames; an INS sample is
  // emitted when the latitude frame arrives and uses other fields at most
  // this old, ns.
  std::int64_t ins_max_field_age_ns = 50'000'000;

  void Check() const;  // throws OptionError
};

struct OdometryMeasurement {
  TimestampNs time_ns = 0;
  double speed_mps = std::numeric_limits<double>::quiet_NaN();  // NaN when not in this frame
  double yaw_rate_radps = std::numeric_limits<double>::quiet_NaN();
};

struct InsMeasurement {
  TimestampNs time_ns = 0;
  double latitude_deg = 0, longitude_deg = 0;
  double altitude_m = std::numeric_limits<double>::quiet_NaN();
  double roll_rad = std::numeric_limits<double>::quiet_NaN();
  double pitch_rad = std::numeric_limits<double>::quiet_NaN();
  double yaw_rad = std::numeric_limits<double>::quiet_NaN();
};

struct CanDecoded {
  std::optional<OdometryMeasurement> odometry;
  std::optional<InsMeasurement> ins;
};

struct CanDecoderCounters {
  std::uint64_t frames = 0;
  std::uint64_t unknown_ids = 0;   // id not in the DBC
  std::uint64_t short_frames = 0;  // fewer bytes than a mapped signal needs, or RTR
  std::uint64_t bad_values = 0;    // non-finite after scaling
  std::uint64_t odometry = 0;      // measurements produced
  std::uint64_t ins = 0;
};

class CanOdometryDecoder {
 public:
  // Throws InputError naming the DBC file:line for unknown message/signal
  // names, multiplexed signals and units it cannot convert.
  CanOdometryDecoder(DbcDatabase db, const CanOdometryOptions& options);

  CanDecoded Decode(const CanFrame& frame);
  const CanDecoderCounters& Counters() const { return counters_; }
  const DbcDatabase& Database() const { return db_; }

 private:
  enum class Quantity {
    kSpeed,
    kYawRate,
    kWheel,
    kLatitude,
    kLongitude,
    kAltitude,
    kRoll,
    kPitch,
    kYaw
  };
  struct Bound {
    const DbcSignal* signal = nullptr;
    Quantity quantity;
    double scale = 1.0;
    int wheel = 0;
  };
  struct Latest {
    double value = std::numeric_limits<double>::quiet_NaN();
    TimestampNs time_ns = 0;
  };

  void Bind(const CanSignalMapping& m, Quantity q, int wheel = 0);

  DbcDatabase db_;
  CanOdometryOptions options_;
  // Key: id | extended flag in bit 31.
  std::multimap<std::uint32_t, Bound> bindings_;
  std::map<std::uint32_t, bool> logged_unknown_;
  Latest wheels_[4];
  int wheels_mapped_ = 0;
  Latest ins_fields_[6];
  CanDecoderCounters counters_;
};

// SI scale of a DBC unit for a kind of quantity; nullopt when unknown.
// kind: "speed" (m/s), "rate" (rad/s), "angle" (rad), "degrees", "length" (m).
std::optional<double> UnitScale(const std::string& unit, const std::string& kind);

}  // namespace edgecarve
