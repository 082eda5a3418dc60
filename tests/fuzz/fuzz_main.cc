// libFuzzer entry point; EDGECARVE_FUZZ_BODY names the body (fuzz_targets.h)
// this executable runs.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/log.h"
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  // Parsers that skip bad input log it; millions of lines of that would
  // only slow the fuzzer down.
  edgecarve::SetLogThreshold(edgecarve::LogLevel::kError);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  edgecarve::fuzz::EDGECARVE_FUZZ_BODY(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
