// Error reporting for bad outside input.
//
// Policy: parsers and readers throw InputError for malformed outside data,
// with the source (file path, device name, request) and line where it makes
// sense. Callers that can go on (a replay skipping one bad frame, a server
// answering one bad request) catch it, count it and continue. Broken internal
// invariants are asserts, never InputError.
#pragma once

#include <stdexcept>
#include <string>

namespace edgecarve {

class InputError : public std::runtime_error {
 public:
  // `where` names the source: "path/to/file:12", "/dev/video0", "socket client 3".
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what) {}
};

// "path:line" for messages.
std::string FileLine(const std::string& path, int line);

// strerror_r in a std::string, for messages that name an errno.
std::string ErrnoText(int error_number);

}  // namespace edgecarve
