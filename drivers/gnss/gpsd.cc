#include <arpa/inet.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"
#include "drivers/gnss/gnss_stream.h"

namespace edgecarve {
namespace {

constexpr std::uint64_t kMaxLoggedBad = 20;

FixQuality QualityFromStatus(int status) {
  switch (status) {
    case 2:
      return FixQuality::kDgps;
    case 3:
      return FixQuality::kRtkFixed;
    case 4:
      return FixQuality::kRtkFloat;
    case 5:
      return FixQuality::kDeadReckoning;
    case 8:
      return FixQuality::kSimulated;
    default:
      return FixQuality::kGps;  // 0 unknown, 1 normal, 6 GNSS+DR
  }
}

double OptionalField(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return GnssFix::kNaN;
  return it->get<double>();
}

// json::value() throws type_error (not InputError) for a field of another
// type, and converts out-of-range numbers with undefined behaviour.
int IntField(const nlohmann::json& j, const char* key, int fallback, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  if (!it->is_number_integer() || it->get<std::int64_t>() < -1'000'000 ||
      it->get<std::int64_t>() > 1'000'000) {
    throw InputError(where, std::string("gpsd field \"") + key + "\" is not a small integer");
  }
  return static_cast<int>(it->get<std::int64_t>());
}

}  // namespace

bool ParseGpsdReport(const std::string& line, const std::string& where, const NmeaOptions& sigmas,
                     GnssFix* fix) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1E400
    throw InputError(where, std::string("malformed gpsd JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(where, "gpsd report is not a JSON object");
  const auto cls = j.find("class");
  if (cls == j.end() || !cls->is_string()) throw InputError(where, "gpsd report without class");
  if (*cls == "ERROR") {
    const auto message = j.find("message");
    throw InputError(where, "gpsd error: " + (message != j.end() && message->is_string()
                                                  ? message->get<std::string>()
                                                  : std::string("(no message)")));
  }
  if (*cls != "TPV") return false;
  const int mode = IntField(j, "mode", 0, where);
  if (mode < 2) return false;
  const double lat = OptionalField(j, "lat"), lon = OptionalField(j, "lon");
  if (!std::isfinite(lat) || !std::isfinite(lon) || std::abs(lat) > 90 || std::abs(lon) > 180) {
    throw InputError(where, "TPV with mode " + std::to_string(mode) + " but no valid lat/lon");
  }
  const auto time = j.find("time");
  if (time == j.end() || !time->is_string()) throw InputError(where, "TPV without time");
  std::string t = time->get<std::string>();
  if (t.size() < 20 || t[10] != 'T' || t.back() != 'Z') {
    throw InputError(where, "TPV time '" + t + "' is not ISO 8601 UTC");
  }
  t[10] = ' ';
  t.pop_back();
  const auto ns = ParseCalendarTimestamp(t);
  if (!ns) throw InputError(where, "TPV time '" + time->get<std::string>() + "' is malformed");

  GnssFix f;
  f.time_ns = *ns;
  f.latitude_deg = lat;
  f.longitude_deg = lon;
  f.quality = QualityFromStatus(IntField(j, "status", 1, where));
  const double msl = OptionalField(j, "altMSL"), hae = OptionalField(j, "altHAE");
  const double sep = OptionalField(j, "geoidSep"), alt = OptionalField(j, "alt");
  if (std::isfinite(msl)) {
    f.altitude_msl_m = msl;
    f.geoid_separation_m = std::isfinite(sep) ? sep : (std::isfinite(hae) ? hae - msl : 0.0);
  } else if (std::isfinite(hae)) {
    f.geoid_separation_m = std::isfinite(sep) ? sep : 0.0;
    f.altitude_msl_m = hae - f.geoid_separation_m;
  } else if (std::isfinite(alt)) {
    f.altitude_msl_m = alt;
    f.geoid_separation_m = std::isfinite(sep) ? sep : 0.0;
  }
  f.speed_mps = OptionalField(j, "speed");
  f.course_deg = OptionalField(j, "track");
  // gpsd's eph is a ~95 % bound; halve it for a 1-sigma figure.
  const double eph = OptionalField(j, "eph");
  f.horizontal_sigma_m = std::isfinite(eph) && eph > 0
                             ? eph / 2.0
                             : sigmas.sigma_by_quality_m[static_cast<int>(f.quality)];
  *fix = f;
  return true;
}

void VisitOptions(OptionVisitor& v, GpsdOptions& o) {
  v.Field("host", o.host);
  v.Field("port", o.port);
  v.Field("unix_socket", o.unix_socket);
  v.Field("device", o.device);
}

void GpsdOptions::Check() const {
  if (unix_socket.empty()) {
    in_addr a{};
    if (inet_pton(AF_INET, host.c_str(), &a) != 1)
      throw BadOption("host", host, "must be a numeric IPv4 address");
    if (port <= 0 || port > 65535) throw BadOption("port", port, "must be in 1..65535");
  } else if (unix_socket.size() >= sizeof(sockaddr_un{}.sun_path)) {
    throw BadOption("unix_socket", unix_socket, "must be shorter than sun_path");
  }
  CheckSection("quality_sigmas", quality_sigmas);
}

GpsdStream::GpsdStream(const GpsdOptions& options) : LineFixStream(64 * 1024), options_(options) {}

std::string GpsdStream::Name() const {
  return options_.unix_socket.empty()
             ? "gpsd:" + options_.host + ":" + std::to_string(options_.port)
             : "gpsd:" + options_.unix_socket;
}

std::string GpsdStream::Open() {
  Close();
  int rc = -1;
  if (options_.unix_socket.empty()) {
    fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return Name() + ": socket: " + ErrnoText(errno);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(options_.port));
    inet_pton(AF_INET, options_.host.c_str(), &a.sin_addr);
    rc = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
  } else {
    fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return Name() + ": socket: " + ErrnoText(errno);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, options_.unix_socket.c_str(), sizeof a.sun_path - 1);
    rc = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  if (rc != 0) {
    const std::string err = Name() + ": connect: " + ErrnoText(errno);
    Close();
    return err;
  }
  nlohmann::json watch = {{"enable", true}, {"json", true}};
  if (!options_.device.empty()) watch["device"] = options_.device;
  const std::string request = "?WATCH=" + watch.dump() + ";\n";
  if (send(fd_, request.data(), request.size(), MSG_NOSIGNAL) !=
      static_cast<ssize_t>(request.size())) {
    const std::string err = Name() + ": sending WATCH: " + ErrnoText(errno);
    Close();
    return err;
  }
  Adopt(fd_);
  return {};
}

ReadStatus GpsdStream::Next(GnssFix* fix, DurationNs timeout_ns) {
  // A daemon socket closing is a loss, not an end.
  return ReadFix(timeout_ns, /*end_is_loss=*/true, [&](const std::string& line) {
    if (line.empty()) return false;
    try {
      return ParseGpsdReport(line, Name(), options_.quality_sigmas, fix);
    } catch (const InputError& e) {
      if (bad_++ < kMaxLoggedBad) {
        EC_LOG(kWarning, "gnss") << "skipping report: " << e.what();
      }
    }
    return false;
  });
}

}  // namespace edgecarve
