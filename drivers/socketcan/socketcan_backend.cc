// Registers a live CAN_RAW socket (drivers/can) as the CAN backend "socketcan".
#include "drivers/can/can_input.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {

void RegisterSocketcanBackend(BackendRegistry& registry) {
  CanBackend b;
  b.info.name = "socketcan";
  b.info.summary = "a SocketCAN network interface (CAN_RAW)";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<SocketCanOptions>>(); };
  b.info.texts = {{"interface", "", "SocketCAN network interface."}};
  b.open = [](const BackendOptions& o, LogReplayTiming) -> std::unique_ptr<CanFrameInput> {
    return std::make_unique<CanRawInput>(OptionsAs<SocketCanOptions>(o).interface);
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
