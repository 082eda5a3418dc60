// Logging: one line per message to stderr, journald-aware.
//
// This is the one process-wide facility of edgecarve (like glog): a level
// threshold and whole-line writes. Under systemd (JOURNAL_STREAM set) lines
// carry the sd-daemon "<N>" priority prefix so journald keeps the level;
// otherwise they carry a UTC time. Thread-safe: each line is one write(2).
//
//   EC_LOG(kWarning, "replay") << "skipping " << path << ": " << reason;
#pragma once

#include <sstream>
#include <string_view>

namespace edgecarve {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

void SetLogThreshold(LogLevel level);
LogLevel LogThreshold();
bool LogEnabled(LogLevel level);
void WriteLogLine(LogLevel level, std::string_view component, std::string_view message);

// Collects one message and writes it when destroyed.
class LogLine {
 public:
  LogLine(LogLevel level, std::string_view component) : level_(level), component_(component) {}
  LogLine(const LogLine&) = delete;
  LogLine& operator=(const LogLine&) = delete;
  ~LogLine() { WriteLogLine(level_, component_, stream_.str()); }

  template <typename T>
  LogLine& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  LogLevel level_;
  std::string_view component_;
  std::ostringstream stream_;
};

}  // namespace edgecarve

#define EC_LOG(level, component)                                \
  if (!::edgecarve::LogEnabled(::edgecarve::LogLevel::level)) { \
  } else                                                        \
    ::edgecarve::LogLine(::edgecarve::LogLevel::level, component)
