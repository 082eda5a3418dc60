// Registers a candump log replayed on the daemon clock
// (drivers/fusion/log_replay.h) as the CAN backend "candump_log".
#include "drivers/fusion/log_replay.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {

void RegisterCandumpLogBackend(BackendRegistry& registry) {
  CanBackend b;
  b.info.name = "candump_log";
  b.info.summary = "a log written by candump -l, replayed on the daemon clock";
  b.info.default_options = [] { return std::make_unique<BackendOptionsOf<LogFileOptions>>(); };
  b.info.texts = {
      {"path", "", "candump log file (candump -l format)."},
      {"interface", "", "Only frames logged on this interface are used; empty = all of them."}};
  b.first_record_time = [](const BackendOptions& o) {
    const auto& log = OptionsAs<LogFileOptions>(o);
    return FirstCandumpTime(log.path, log.interface);
  };
  b.open = [](const BackendOptions& o, LogReplayTiming timing) -> std::unique_ptr<CanFrameInput> {
    const auto& log = OptionsAs<LogFileOptions>(o);
    return std::make_unique<ReplayedCandumpInput>(log.path, log.interface, timing);
  };
  registry.Add(std::move(b));
}

}  // namespace edgecarve
