// Parser of can-utils' candump log format ("candump -l" / "-L"):
//   (1700000000.123456) can0 1A0#0E100E10
//   (1700000000.123456) can0 18FEF100#0102          29-bit id (8 hex digits)
//   (1700000000.123456) can0 123##1DEADBEEF         CAN FD, first nibble = flags
//   (1700000000.123456) can0 321#R                  RTR (optionally #R<len>)
// Trailing tokens (python-can's direction "R"/"T") are ignored.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "drivers/can/can_frame.h"

namespace edgecarve {

struct CandumpLine {
  CanFrame frame;
  std::string interface;  // "can0"
};

// Throws InputError(where, reason) for a malformed line.
CandumpLine ParseCandumpLine(std::string_view line, const std::string& where);

// Reads a log line by line. Malformed lines are logged, counted and skipped,
// so one corrupt record does not end a replay.
class CandumpLogReader {
 public:
  // Throws InputError when the file cannot be opened.
  explicit CandumpLogReader(const std::filesystem::path& path);

  // Next well-formed frame; false at the end of the file.
  bool Next(CandumpLine* out);

  std::uint64_t BadLines() const { return bad_lines_; }
  int LineNumber() const { return line_no_; }

 private:
  std::string path_;
  std::ifstream in_;
  int line_no_ = 0;
  std::uint64_t bad_lines_ = 0;
};

}  // namespace edgecarve
