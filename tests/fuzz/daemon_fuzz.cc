// The daemon's outside inputs: its YAML configuration and socket requests.
#include <cstdint>
#include <string>

#include "core/common/error.h"
#include "daemon/config.h"
#include "daemon/protocol.h"
#include "tests/fuzz/fuzz_targets.h"

namespace edgecarve::fuzz {

void FuzzConfig(std::string_view data) {
  DaemonOptions options;
  try {
    options = ParseConfig(std::string(data), "fuzz.yaml");
  } catch (const InputError&) {
    return;
  }
  // The effective configuration the daemon prints must parse back to
  // itself (the promise of config.h), for every accepted input: string
  // values that are not UTF-8, which the YAML emitter cannot write back,
  // are rejected by ParseConfig (finding #9, docs/RELIABILITY.md).
  const std::string yaml = EffectiveConfigYaml(options);
  DaemonOptions again;
  try {
    again = ParseConfig(yaml, "effective.yaml");
  } catch (const InputError& e) {
    throw PropertyViolation(std::string("effective configuration rejected: ") + e.what());
  }
  Require(EffectiveConfigYaml(again) == yaml, "effective configuration does not round-trip");
}

void FuzzRequest(std::string_view data) {
  try {
    const Request request = ParseRequest(data);
    Require(!request.name.empty() && request.params.is_object(), "request shape");
    // Replies echo request text; they must stay one valid JSON line.
    const std::string line =
        ErrorLine("bad " + request.name + " " +
                  request.params.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    Require(!line.empty() && line.back() == '\n' && line.find('\n') == line.size() - 1,
            "reply is not one line");
  } catch (const InputError& e) {
    const std::string line = ErrorLine(e.what());
    Require(line.find('\n') == line.size() - 1, "error reply is not one line");
    Require(!nlohmann::json::parse(line, nullptr, false).is_discarded(),
            "error reply is not valid JSON");
  }
}

}  // namespace edgecarve::fuzz
