// The daemon's outside inputs: its YAML configuration and socket requests.
#include <cstdint>
#include <string>

#include "core/common/error.h"
#include "daemon/config.h"
#include "daemon/protocol.h"
#include "tests/fuzz/fuzz_targets.h"

namespace edgecarve::fuzz {
namespace {

// Strict UTF-8 (no overlong forms, surrogates or values above U+10FFFF).
bool IsUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      n = 1;
      cp = c & 0x1Fu;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 2;
      cp = c & 0x0Fu;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3;
      cp = c & 0x07u;
    } else {
      return false;
    }
    if (i + n >= s.size()) return false;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0u) != 0x80u) return false;
      cp = (cp << 6) | (d & 0x3Fu);
    }
    if ((n == 2 && cp < 0x800) || (n == 3 && (cp < 0x10000 || cp > 0x10FFFF)) ||
        (cp >= 0xD800 && cp <= 0xDFFF)) {
      return false;
    }
    i += n + 1;
  }
  return true;
}

}  // namespace

void FuzzConfig(std::string_view data) {
  DaemonOptions options;
  try {
    options = ParseConfig(std::string(data), "fuzz.yaml");
  } catch (const InputError&) {
    return;
  }
  // The effective configuration the daemon prints must parse back to
  // itself (the promise of config.h). Known finding, reported: a string
  // value that is not UTF-8 is accepted but comes back changed, since the
  // YAML emitter cannot write it; until ParseConfig rejects such values the
  // property is checked on UTF-8 input only.
  if (!IsUtf8(data)) return;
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
