#include "drivers/can/can_odometry.h"

#include <cmath>
#include <numbers>
#include <utility>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {
namespace {

constexpr std::uint32_t kExtendedKey = 0x80000000u;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kMaxLoggedUnknownIds = 32;

std::uint32_t Key(std::uint32_t id, bool extended) { return id | (extended ? kExtendedKey : 0); }

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::optional<double> UnitScale(const std::string& unit_in, const std::string& kind) {
  const std::string u = Lower(unit_in);
  if (kind == "speed") {
    if (u == "m/s" || u == "mps") return 1.0;
    if (u == "km/h" || u == "kph" || u == "kmh") return 1.0 / 3.6;
    if (u == "mph") return 0.44704;
  } else if (kind == "rate") {
    if (u == "rad/s") return 1.0;
    if (u == "deg/s" || u == "\xc2\xb0/s" || u == "dps") return kDeg;
  } else if (kind == "angle") {
    if (u == "rad") return 1.0;
    if (u == "deg" || u == "\xc2\xb0" || u == "degree" || u == "degrees") return kDeg;
  } else if (kind == "degrees") {
    if (u == "deg" || u == "\xc2\xb0" || u == "degree" || u == "degrees") return 1.0;
    if (u == "rad") return 1.0 / kDeg;
  } else if (kind == "length") {
    if (u == "m") return 1.0;
    if (u == "cm") return 0.01;
    if (u == "mm") return 0.001;
    if (u == "ft") return 0.3048;
  }
  return std::nullopt;
}

void CanOdometryOptions::Check() const {
  if (dbc_path.empty()) throw BadOption("dbc_path", dbc_path, "must name the DBC file");
  const std::pair<const char*, const CanSignalMapping*> all[] = {
      {"vehicle_speed", &vehicle_speed},   {"wheel_speed_fl", &wheel_speed_fl},
      {"wheel_speed_fr", &wheel_speed_fr}, {"wheel_speed_rl", &wheel_speed_rl},
      {"wheel_speed_rr", &wheel_speed_rr}, {"yaw_rate", &yaw_rate},
      {"ins_latitude", &ins_latitude},     {"ins_longitude", &ins_longitude},
      {"ins_altitude", &ins_altitude},     {"ins_roll", &ins_roll},
      {"ins_pitch", &ins_pitch},           {"ins_yaw", &ins_yaw}};
  for (const auto& [name, m] : all) {
    if (m->Mapped() && m->message.empty()) {
      throw BadOption(std::string(name) + ".message", m->message,
                      "must name the message of signal " + m->signal);
    }
    if (!std::isfinite(m->scale)) {
      throw BadOption(std::string(name) + ".scale", m->scale, "must be finite");
    }
  }
  const bool wheels = wheel_speed_fl.Mapped() || wheel_speed_fr.Mapped() ||
                      wheel_speed_rl.Mapped() || wheel_speed_rr.Mapped();
  const bool ins = ins_latitude.Mapped() || ins_longitude.Mapped();
  if (!vehicle_speed.Mapped() && !wheels && !ins) {
    throw BadOption("vehicle_speed.signal", vehicle_speed.signal,
                    "must be mapped, or wheel speeds, or an INS solution");
  }
  if (ins_latitude.Mapped() != ins_longitude.Mapped()) {
    throw BadOption("ins_longitude.signal", ins_longitude.signal,
                    "must be mapped together with ins_latitude");
  }
  if (ins_max_field_age_ns <= 0)
    throw BadOption("ins_max_field_age_ns", ins_max_field_age_ns, "must be > 0");
}

CanOdometryDecoder::CanOdometryDecoder(DbcDatabase db, const CanOdometryOptions& options)
    : db_(std::move(db)), options_(options) {
  options.Check();
  Bind(options.vehicle_speed, Quantity::kSpeed);
  if (!options.vehicle_speed.Mapped()) {
    const CanSignalMapping* wheels[] = {&options.wheel_speed_fl, &options.wheel_speed_fr,
                                        &options.wheel_speed_rl, &options.wheel_speed_rr};
    for (int w = 0; w < 4; ++w) {
      if (wheels[w]->Mapped()) {
        Bind(*wheels[w], Quantity::kWheel, w);
        ++wheels_mapped_;
      }
    }
  }
  Bind(options.yaw_rate, Quantity::kYawRate);
  Bind(options.ins_latitude, Quantity::kLatitude);
  Bind(options.ins_longitude, Quantity::kLongitude);
  Bind(options.ins_altitude, Quantity::kAltitude);
  Bind(options.ins_roll, Quantity::kRoll);
  Bind(options.ins_pitch, Quantity::kPitch);
  Bind(options.ins_yaw, Quantity::kYaw);
}

void CanOdometryDecoder::Bind(const CanSignalMapping& m, Quantity q, int wheel) {
  if (!m.Mapped()) return;
  const DbcMessage* msg = db_.FindByName(m.message);
  if (msg == nullptr) throw InputError(db_.Path(), "no message named " + m.message);
  const DbcSignal* sig = msg->FindSignal(m.signal);
  if (sig == nullptr) {
    throw InputError(FileLine(db_.Path(), msg->line),
                     "message " + m.message + " has no signal " + m.signal);
  }
  if (const std::string err = db_.CheckSignalUsable(*sig); !err.empty()) {
    throw InputError("", err);
  }
  const char* kind = "speed";
  switch (q) {
    case Quantity::kYawRate:
      kind = "rate";
      break;
    case Quantity::kLatitude:
    case Quantity::kLongitude:
      kind = "degrees";
      break;
    case Quantity::kAltitude:
      kind = "length";
      break;
    case Quantity::kRoll:
    case Quantity::kPitch:
    case Quantity::kYaw:
      kind = "angle";
      break;
    default:
      break;
  }
  double scale = m.scale;
  if (scale == 0.0) {
    const auto s = UnitScale(sig->unit, kind);
    if (!s) {
      throw InputError(FileLine(db_.Path(), sig->line),
                       "cannot convert unit '" + sig->unit + "' of signal " + sig->name + " (a " +
                           kind + "); set its scale in the configuration");
    }
    scale = *s;
  }
  bindings_.emplace(Key(msg->id, msg->extended), Bound{sig, q, scale, wheel});
}

CanDecoded CanOdometryDecoder::Decode(const CanFrame& frame) {
  ++counters_.frames;
  CanDecoded out;
  const std::uint32_t key = Key(frame.id, frame.extended);
  if (db_.Find(frame.id, frame.extended) == nullptr) {
    ++counters_.unknown_ids;
    if (logged_unknown_.size() < kMaxLoggedUnknownIds &&
        logged_unknown_.emplace(key, true).second) {
      EC_LOG(kWarning, "can") << "frame id "
                              << FormatCanFrame(frame).substr(0, frame.extended ? 8 : 3)
                              << " is not in " << db_.Path() << "; ignoring it"
                              << (logged_unknown_.size() == kMaxLoggedUnknownIds
                                      ? " (no more unknown ids will be logged)"
                                      : "");
    }
    return out;
  }
  auto [begin, end] = bindings_.equal_range(key);
  if (begin == end) return out;  // known but unmapped message
  if (frame.rtr) {
    ++counters_.short_frames;
    return out;
  }
  bool wheel_seen = false, lat_seen = false;
  double lat = 0, lon = 0;
  OdometryMeasurement odo;
  odo.time_ns = frame.time_ns;
  bool odo_seen = false;
  for (auto it = begin; it != end; ++it) {
    const Bound& b = it->second;
    if (!SignalFits(*b.signal, frame.len)) {
      ++counters_.short_frames;
      EC_LOG(kWarning, "can") << "frame " << FormatCanFrame(frame) << " too short for signal "
                              << b.signal->name;
      continue;
    }
    const double v = DecodeSignal(*b.signal, frame.data.data()) * b.scale;
    if (!std::isfinite(v)) {
      ++counters_.bad_values;
      continue;
    }
    switch (b.quantity) {
      case Quantity::kSpeed:
        odo.speed_mps = v;
        odo_seen = true;
        break;
      case Quantity::kYawRate:
        odo.yaw_rate_radps = options_.yaw_rate_clockwise_positive ? -v : v;
        odo_seen = true;
        break;
      case Quantity::kWheel:
        wheels_[b.wheel] = {v, frame.time_ns};
        wheel_seen = true;
        break;
      case Quantity::kLatitude:
        lat = v;
        lat_seen = true;
        break;
      case Quantity::kLongitude:
        lon = v;
        ins_fields_[0] = {v, frame.time_ns};
        break;
      default:
        ins_fields_[static_cast<int>(b.quantity) - static_cast<int>(Quantity::kAltitude) + 1] = {
            v, frame.time_ns};
        break;
    }
  }
  if (wheel_seen) {
    double sum = 0;
    int n = 0;
    const CanSignalMapping* wheels[] = {&options_.wheel_speed_fl, &options_.wheel_speed_fr,
                                        &options_.wheel_speed_rl, &options_.wheel_speed_rr};
    for (int w = 0; w < 4; ++w) {
      if (!wheels[w]->Mapped()) continue;
      if (std::isnan(wheels_[w].value) ||
          frame.time_ns - wheels_[w].time_ns > options_.ins_max_field_age_ns) {
        continue;
      }
      sum += wheels_[w].value;
      ++n;
    }
    if (n == wheels_mapped_) {
      odo.speed_mps = sum / n;
      odo_seen = true;
    }
  }
  if (odo_seen) {
    ++counters_.odometry;
    out.odometry = odo;
  }
  if (lat_seen) {
    auto fresh = [&](const Latest& l) {
      return !std::isnan(l.value) && frame.time_ns - l.time_ns <= options_.ins_max_field_age_ns
                 ? l.value
                 : std::numeric_limits<double>::quiet_NaN();
    };
    InsMeasurement ins;
    ins.time_ns = frame.time_ns;
    ins.latitude_deg = lat;
    ins.longitude_deg = std::isnan(fresh(ins_fields_[0])) ? lon : fresh(ins_fields_[0]);
    ins.altitude_m = fresh(ins_fields_[1]);
    ins.roll_rad = fresh(ins_fields_[2]);
    ins.pitch_rad = fresh(ins_fields_[3]);
    ins.yaw_rad = fresh(ins_fields_[4]);
    if (!std::isnan(ins.longitude_deg)) {
      ++counters_.ins;
      out.ins = ins;
    }
  }
  return out;
}

}  // namespace edgecarve
