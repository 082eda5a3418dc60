#include "core/common/log.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

namespace edgecarve {
namespace {

std::atomic<int>& Threshold() {
  static std::atomic<int> threshold{static_cast<int>(LogLevel::kInfo)};
  return threshold;
}

bool UnderJournal() {
  static const bool under_journal = std::getenv("JOURNAL_STREAM") != nullptr;
  return under_journal;
}

}  // namespace

void SetLogThreshold(LogLevel level) { Threshold().store(static_cast<int>(level)); }
LogLevel LogThreshold() { return static_cast<LogLevel>(Threshold().load()); }
bool LogEnabled(LogLevel level) { return static_cast<int>(level) >= Threshold().load(); }

void WriteLogLine(LogLevel level, std::string_view component, std::string_view message) {
  static constexpr const char* kSyslogPrefix[] = {"<7>", "<6>", "<4>", "<3>"};
  static constexpr char kLetter[] = {'D', 'I', 'W', 'E'};
  const int index = static_cast<int>(level);
  std::string line;
  line.reserve(message.size() + component.size() + 48);
  if (UnderJournal()) {
    line += kSyslogPrefix[index];
  } else {
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    std::tm utc{};
    gmtime_r(&now.tv_sec, &utc);
    char stamp[40];
    std::snprintf(stamp, sizeof stamp, "%02d:%02d:%02d.%03ld %c ", utc.tm_hour, utc.tm_min,
                  utc.tm_sec, now.tv_nsec / 1'000'000, kLetter[index]);
    line += stamp;
  }
  line += component;
  line += ": ";
  line += message;
  line += '\n';
  // One write per line keeps lines from different threads whole.
  const ssize_t ignored = ::write(STDERR_FILENO, line.data(), line.size());
  (void)ignored;
}

}  // namespace edgecarve
