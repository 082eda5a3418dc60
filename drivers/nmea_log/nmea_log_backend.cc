// Registers a file of NMEA sentences replayed on the daemon clock
// (drivers/fusion/log_replay.h) as the GNSS backend "nmea_log".
#include "drivers/fusion/log_replay.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {
namespace {

// A log is read like a serial port that is not a terminal (no baud), with
// the default sentence options.
NmeaSerialOptions SerialOptionsOf(const BackendOptions& o) {
  NmeaSerialOptions serial;
  serial.device = OptionsAs<LogFileOptions>(o).path;
  return serial;
}

}  // namespace

void RegisterNmeaLogBackend(BackendRegistry& registry) {
  GnssBackend b;
  b.info.name = "nmea_log";
  b.info.summary = "a file of NMEA sentences replayed on the daemon clock";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<LogFileOptions>>(); };
  b.info.texts = {{"path", "", "File of NMEA sentences."},
                  {"interface", "", "Not used for NMEA logs."}};
  b.first_record_time = [](const BackendOptions& o) {
    return FirstNmeaFixTime(SerialOptionsOf(o));
  };
  b.open = [](const BackendOptions& o, LogReplayTiming timing) -> std::unique_ptr<GnssFixStream> {
    return std::make_unique<ReplayedNmeaLogStream>(SerialOptionsOf(o), timing);
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
