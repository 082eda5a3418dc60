#include "drivers/replay/timestamps_file.h"

#include <cerrno>
#include <fstream>
#include <string>

#include "core/common/error.h"

namespace edgecarve {

std::vector<TimestampNs> ReadTimestampsFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  std::vector<TimestampNs> times;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto t = ParseCalendarTimestamp(line);
    if (!t) {
      throw InputError(
          FileLine(path.string(), line_number),
          "malformed timestamp '" + line + "' (expected YYYY-MM-DD hh:mm:ss.nnnnnnnnn)");
    }
    if (!times.empty() && *t < times.back()) {
      throw InputError(FileLine(path.string(), line_number), "timestamp goes backwards");
    }
    times.push_back(*t);
  }
  if (times.empty()) throw InputError(path.string(), "no timestamps");
  return times;
}

void WriteTimestampsFile(const std::filesystem::path& path, const std::vector<TimestampNs>& times) {
  std::ofstream out(path);
  if (!out) throw InputError(path.string(), "cannot create: " + ErrnoText(errno));
  for (const TimestampNs t : times) out << FormatCalendarTimestamp(t) << '\n';
  if (!out) throw InputError(path.string(), "write failed: " + ErrnoText(errno));
}

}  // namespace edgecarve
