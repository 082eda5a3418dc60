// Registers GigE Vision cameras (Aravis) as the camera backend "aravis".
#include "drivers/aravis/aravis_camera.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {

void RegisterAravisBackend(BackendRegistry& registry) {
  CameraBackend b;
  b.info.name = "aravis";
  b.info.summary = "GigE Vision cameras through Aravis 0.8";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<AravisOptions>>(); };
  b.info.texts = {
      {"camera", "",
       "GigE Vision camera to open: \"address\" or \"name@address\" (IPv4). Never empty: an empty "
       "name would broadcast a discovery on every interface."},
      {"width", "pixels", "Region of interest width; 0 = keep the camera's."},
      {"height", "pixels", "Region of interest height; 0 = keep the camera's."},
      {"offset_x", "pixels", "Region of interest origin x."},
      {"offset_y", "pixels", "Region of interest origin y."},
      {"frame_rate_hz", "", "AcquisitionFrameRate set on the camera; 0 = keep the camera's."},
      {"exposure_us", "", "ExposureTime set on the camera; 0 = keep the camera's."},
      {"gain_db", "", "Gain set on the camera; negative = keep the camera's."},
      {"buffer_count", "", "Stream buffers in the pool (at least 2)."},
      {"packet_socket", "",
       "Try the PF_PACKET receive ring; without CAP_NET_RAW Aravis falls back to UDP sockets."},
      {"socket_buffer_bytes", "",
       "UDP receive buffer; 0 = one frame's payload. The kernel caps it at net.core.rmem_max."}};
  b.image_size = [](const BackendOptions& o) {
    const auto& a = OptionsAs<AravisOptions>(o);
    return std::pair{a.width, a.height};
  };
  b.open = [](const BackendOptions& o) -> std::unique_ptr<CameraSource> {
    return std::make_unique<AravisCamera>(OptionsAs<AravisOptions>(o));
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
