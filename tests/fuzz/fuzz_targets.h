// Fuzz target bodies, shared by the libFuzzer executables (fuzz_main.cc)
// and the regression test that replays every seed and every crash input
// under the normal compiler.
//
// Contract checked by every body: a parser of outside input either returns
// or throws edgecarve::InputError. Any other exception escapes the body
// (libFuzzer reports it as a crash), and so does a PropertyViolation when a
// parsed value breaks what the parser promises (round trips, ranges).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace edgecarve::fuzz {

class PropertyViolation : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// Throws PropertyViolation(what) when !ok.
void Require(bool ok, const std::string& what);

// Writes `data` to a file private to this process (parsers that only read
// files are fuzzed through it) and returns its path.
std::string WriteScratchFile(std::string_view data);

using FuzzBody = void (*)(std::string_view data);

struct FuzzTarget {
  const char* name;  // executable fuzz_<name>, corpus tests/fuzz/corpus/<name>/
  FuzzBody body;
};

// Drivers: replay (KITTI text files).
void FuzzOxts(std::string_view data);
void FuzzTimestamps(std::string_view data);
void FuzzKeyValue(std::string_view data);
// Core: meshes.
void FuzzPly(std::string_view data);
// Drivers: GNSS.
void FuzzNmea(std::string_view data);
void FuzzGpsd(std::string_view data);
// Drivers: CAN.
void FuzzCandump(std::string_view data);
void FuzzDbc(std::string_view data);
void FuzzCanDecode(std::string_view data);
// Daemon.
void FuzzConfig(std::string_view data);
void FuzzRequest(std::string_view data);

}  // namespace edgecarve::fuzz
