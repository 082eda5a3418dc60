#include "tools/ctl/export_command.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "core/common/error.h"
#include "daemon/state/map_state.h"

namespace edgecarve {

const char* const kExportUsage =
    "Usage: edgecarvectl export [--state-dir DIR] -o FILE [--map N] [--run N]\n"
    "\n"
    "Writes the map of a state directory (frozen tiles of every run plus the live\n"
    "surface of the last snapshot of runs not yet frozen) as one binary PLY in the\n"
    "map's frame, vertices at the same position welded. Reads the files only; no\n"
    "daemon is needed (stop it or copy the directory first for a consistent view).\n"
    "\n"
    "  --state-dir DIR  default $EDGECARVE_STATE_DIR, else /var/lib/edgecarve\n"
    "  -o FILE          output PLY, '-' = stdout\n"
    "  --map N          an older map of the directory (default: the newest)\n"
    "  --run N          only the surface made by run N\n"
    "A summary line (JSON) goes to stderr.\n";

namespace {

int ExportUsage(const std::string& problem) {
  std::fprintf(stderr, "edgecarvectl export: %s\n\n%s", problem.c_str(), kExportUsage);
  return 2;
}

bool ParseCount(const std::string& text, std::uint64_t* out) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v == 0) return false;
  *out = v;
  return true;
}

}  // namespace

int RunExportCommand(int argc, char** argv) {
  std::string dir = "/var/lib/edgecarve";
  if (const char* env = std::getenv("EDGECARVE_STATE_DIR"); env != nullptr && *env != '\0') {
    dir = env;
  }
  std::string output;
  std::uint64_t map = 0;
  std::optional<std::uint64_t> run;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    std::string v;
    if (arg == "export") {
      continue;
    } else if (arg == "-h" || arg == "--help") {
      std::fputs(kExportUsage, stdout);
      return 0;
    } else if (arg == "--state-dir") {
      if (!value(&dir)) return ExportUsage("--state-dir needs a directory");
    } else if (arg == "--socket") {
      if (!value(&v)) return ExportUsage("--socket needs a path");  // not used by export
    } else if (arg == "-o") {
      if (!value(&output)) return ExportUsage("-o needs a file");
    } else if (arg == "--map") {
      if (!value(&v) || !ParseCount(v, &map)) return ExportUsage("--map needs a map number");
    } else if (arg == "--run") {
      std::uint64_t r = 0;
      if (!value(&v) || !ParseCount(v, &r)) return ExportUsage("--run needs a run number");
      run = r;
    } else {
      return ExportUsage("unexpected argument '" + arg + "'");
    }
  }
  if (output.empty()) return ExportUsage("needs -o FILE");
  try {
    ExportSummary summary;
    if (output == "-") {
      summary = ExportMap(dir, map, run, std::cout);
      std::cout.flush();
      if (!std::cout) throw InputError("stdout", "write failed");
    } else {
      std::ofstream out(output, std::ios::binary);
      if (!out) throw InputError(output, "cannot create");
      summary = ExportMap(dir, map, run, out);
      out.close();
      if (!out) throw InputError(output, "write failed");
    }
    std::fprintf(stderr,
                 "{\"class\":\"EXPORT\",\"map\":%llu,\"runs\":%llu,\"pieces\":%llu,"
                 "\"live_snapshots\":%llu,\"vertices\":%llu,\"triangles\":%llu}\n",
                 static_cast<unsigned long long>(summary.map),
                 static_cast<unsigned long long>(summary.runs),
                 static_cast<unsigned long long>(summary.pieces),
                 static_cast<unsigned long long>(summary.live_snapshots),
                 static_cast<unsigned long long>(summary.vertices),
                 static_cast<unsigned long long>(summary.triangles));
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "edgecarvectl export: %s\n", e.what());
    return 1;
  }
}

}  // namespace edgecarve
