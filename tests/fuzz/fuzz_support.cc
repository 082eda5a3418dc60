#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/fuzz/fuzz_targets.h"

namespace edgecarve::fuzz {

void Require(bool ok, const std::string& what) {
  if (!ok) throw PropertyViolation(what);
}

std::string WriteScratchFile(std::string_view data) {
  // One file per process: libFuzzer runs inputs sequentially, and parallel
  // jobs or ctest runs are separate processes.
  const auto path = std::filesystem::temp_directory_path() /
                    ("edgecarve-fuzz-" + std::to_string(::getpid()) + ".txt");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  out.close();
  Require(static_cast<bool>(out), "cannot write scratch file " + path.string());
  return path.string();
}

}  // namespace edgecarve::fuzz
