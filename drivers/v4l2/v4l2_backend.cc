// Registers V4L2 capture cameras as the camera backend "v4l2".
#include "drivers/registry/backend_registry.h"
#include "drivers/v4l2/v4l2_camera.h"

namespace edgecarve {

void RegisterV4l2Backend(BackendRegistry& registry) {
  CameraBackend b;
  b.info.name = "v4l2";
  b.info.summary = "V4L2 capture devices (USB, CSI cameras)";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<V4l2Options>>(); };
  b.info.texts = {
      {"device", "", "V4L2 capture device."},
      {"width", "pixels", "Requested image width."},
      {"height", "pixels", "Requested image height."},
      {"frame_rate_hz", "", "Requested frame rate (VIDIOC_S_PARM); 0 = the driver's default."},
      {"accept_other_size", "",
       "Accept the size the driver adjusts the request to instead of failing (the intrinsics "
       "must match it)."},
      {"buffer_count", "", "Memory-mapped capture buffers requested (at least 4)."}};
  b.image_size = [](const BackendOptions& o) {
    const auto& v = OptionsAs<V4l2Options>(o);
    return std::pair{v.width, v.height};
  };
  b.open = [](const BackendOptions& o) -> std::unique_ptr<CameraSource> {
    return std::make_unique<V4l2Camera>(OptionsAs<V4l2Options>(o));
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
