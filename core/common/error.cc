#include "core/common/error.h"

#include <cstring>

namespace edgecarve {

std::string FileLine(const std::string& path, int line) {
  return path + ":" + std::to_string(line);
}

std::string ErrnoText(int error_number) {
  char buffer[256];
  // GNU strerror_r may return a static string instead of filling the buffer.
  const char* text = strerror_r(error_number, buffer, sizeof buffer);
  return std::string(text) + " (errno " + std::to_string(error_number) + ")";
}

}  // namespace edgecarve
