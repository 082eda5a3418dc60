// Registers an NMEA receiver on a serial device (drivers/gnss) as the GNSS
// backend "nmea".
#include "drivers/gnss/gnss_stream.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {

void RegisterNmeaBackend(BackendRegistry& registry) {
  GnssBackend b;
  b.info.name = "nmea";
  b.info.summary = "an NMEA 0183 receiver on a serial device or pty";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<NmeaSerialOptions>>(); };
  b.info.texts = {
      {"device", "", "Serial device (or pty, or a file of sentences) the NMEA receiver writes to."},
      {"baud", "",
       "Serial speed, 4800 to 921600 baud; ignored when the device is not a terminal."}};
  b.open = [](const BackendOptions& o, LogReplayTiming) -> std::unique_ptr<GnssFixStream> {
    return std::make_unique<NmeaSerialStream>(OptionsAs<NmeaSerialOptions>(o));
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
