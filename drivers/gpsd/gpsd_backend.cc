// Registers fixes from gpsd (drivers/gnss) as the GNSS backend "gpsd".
#include "drivers/gnss/gnss_stream.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {

void RegisterGpsdBackend(BackendRegistry& registry) {
  GnssBackend b;
  b.info.name = "gpsd";
  b.info.summary = "fixes from gpsd's JSON service (TCP or a Unix socket)";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<GpsdOptions>>(); };
  b.info.texts = {
      {"host", "", "Numeric address of gpsd's TCP service, used when unix_socket is empty."},
      {"port", "", "TCP port of gpsd."},
      {"unix_socket", "", "Path of a gpsd JSON socket to use instead of TCP; empty = TCP."},
      {"device", "", "Device gpsd should report for; empty = all of its devices."}};
  b.open = [](const BackendOptions& o, LogReplayTiming) -> std::unique_ptr<GnssFixStream> {
    return std::make_unique<GpsdStream>(OptionsAs<GpsdOptions>(o));
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
