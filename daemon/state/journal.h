// The state directory's journal ("<state_dir>/journal"): the single record
// of what the map on disk is. Every file of the map (frozen tile pieces, live
// snapshots) is written and made durable first, and only then named by a
// journal record, so a record never names a file that a crash could have
// lost, and a file no record names is not part of the map (never guessed).
//
// Format: one record per line, "<json> #<16 hex digits>\n", the digits being
// the FNV-1a 64 hash of the JSON text. Records are appended and fsync'ed one
// batch at a time. Reading stops at the first line that is incomplete or
// whose hash does not match (a torn tail after a power cut): the records
// before it are the newest consistent state. The record types are listed in
// docs/DAEMON.md ("State directory").
// Threading: Append() from any thread (serialised by a mutex).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace edgecarve {

struct JournalContents {
  std::vector<nlohmann::json> records;  // the consistent prefix, in order
  std::uint64_t good_bytes = 0;         // length of that prefix in the file
  std::uint64_t file_bytes = 0;
  std::uint64_t bad_records = 0;  // lines at and after the first bad one
};

// Reads <dir>/journal (a missing file is an empty journal). Throws
// InputError when the file exists but cannot be read.
JournalContents ReadJournal(const std::filesystem::path& dir);

class StateJournal {
 public:
  // Opens <dir>/journal for appending, creating it (and fsync'ing the
  // directory) when absent. A torn tail is first copied to
  // "journal.torn-<offset>" (kept, never deleted) and cut off, so that new
  // records follow the consistent prefix. Throws InputError.
  explicit StateJournal(const std::filesystem::path& dir);
  ~StateJournal();
  StateJournal(const StateJournal&) = delete;
  StateJournal& operator=(const StateJournal&) = delete;

  // Appends the records with one write and one fsync. Throws InputError
  // (path + errno); the journal then holds all of them, a torn tail (ignored
  // by readers) or none.
  void Append(const std::vector<nlohmann::json>& records);
  std::uint64_t Bytes() const;

 private:
  std::filesystem::path path_;
  mutable std::mutex mutex_;
  int fd_ = -1;
  std::uint64_t bytes_ = 0;
};

// The line the journal stores for a record (exposed for tests).
std::string JournalLine(const nlohmann::json& record);

}  // namespace edgecarve
