#include "daemon/state/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "core/common/error.h"
#include "core/common/log.h"
#include "daemon/state/atomic_file.h"

namespace edgecarve {
namespace {

std::uint64_t Fnv1a64(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string HashText(const std::string& text) {
  char digits[17];
  std::snprintf(digits, sizeof digits, "%016llx", static_cast<unsigned long long>(Fnv1a64(text)));
  return digits;
}

void WriteAll(int fd, const std::string& data, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path.string(), "write failed: " + ErrnoText(errno));
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

std::string JournalLine(const nlohmann::json& record) {
  const std::string text = record.dump();
  return text + " #" + HashText(text) + "\n";
}

JournalContents ReadJournal(const std::filesystem::path& dir) {
  JournalContents contents;
  const std::filesystem::path path = dir / "journal";
  std::error_code error;
  if (!std::filesystem::exists(path, error)) return contents;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot read: " + ErrnoText(errno));
  const std::string data((std::istreambuf_iterator<char>(in)), {});
  contents.file_bytes = data.size();
  std::size_t at = 0;
  bool bad = false;
  while (at < data.size()) {
    const std::size_t newline = data.find('\n', at);
    if (bad || newline == std::string::npos) {
      ++contents.bad_records;
      if (newline == std::string::npos) break;
      at = newline + 1;
      continue;
    }
    const std::string line = data.substr(at, newline - at);
    const std::size_t mark = line.rfind(" #");
    nlohmann::json record;
    if (mark != std::string::npos && line.size() - mark == 18 &&
        HashText(line.substr(0, mark)) == line.substr(mark + 2)) {
      record = nlohmann::json::parse(line.substr(0, mark), nullptr, false);
    }
    if (record.is_discarded() || !record.is_object()) {
      bad = true;
      ++contents.bad_records;
    } else {
      contents.records.push_back(std::move(record));
      contents.good_bytes = newline + 1;
    }
    at = newline + 1;
  }
  return contents;
}

StateJournal::StateJournal(const std::filesystem::path& dir) : path_(dir / "journal") {
  const JournalContents contents = ReadJournal(dir);
  const bool existed = std::filesystem::exists(path_);
  if (contents.good_bytes < contents.file_bytes) {
    // Keep the torn bytes for inspection; the map never needs them.
    std::ifstream in(path_, std::ios::binary);
    const std::string data((std::istreambuf_iterator<char>(in)), {});
    const std::filesystem::path torn =
        dir / ("journal.torn-" + std::to_string(contents.good_bytes));
    WriteFileAtomically(torn, [&](std::ostream& out) {
      out.write(data.data() + contents.good_bytes,
                static_cast<std::streamsize>(data.size() - contents.good_bytes));
    });
    EC_LOG(kWarning, "state") << path_.string() << ": " << contents.bad_records
                              << " torn record(s) after byte " << contents.good_bytes
                              << " ignored (copied to " << torn.filename().string() << ")";
  }
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0640);
  if (fd_ < 0) throw InputError(path_.string(), "cannot open: " + ErrnoText(errno));
  if (contents.good_bytes < contents.file_bytes) {
    if (::ftruncate(fd_, static_cast<off_t>(contents.good_bytes)) != 0 || ::fsync(fd_) != 0) {
      const int e = errno;
      ::close(fd_);
      fd_ = -1;
      throw InputError(path_.string(), "cannot cut the torn tail: " + ErrnoText(e));
    }
  }
  bytes_ = contents.good_bytes;
  if (::lseek(fd_, static_cast<off_t>(bytes_), SEEK_SET) < 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw InputError(path_.string(), "seek failed: " + ErrnoText(e));
  }
  if (!existed) SyncDirectory(dir);
}

StateJournal::~StateJournal() {
  if (fd_ >= 0) ::close(fd_);
}

void StateJournal::Append(const std::vector<nlohmann::json>& records) {
  std::string data;
  for (const auto& r : records) data += JournalLine(r);
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    WriteAll(fd_, data, path_);
    if (::fsync(fd_) != 0) throw InputError(path_.string(), "fsync failed: " + ErrnoText(errno));
  } catch (const InputError&) {
    // A partial append must not stay in front of the next one: cut back to
    // the last complete record (the reader would ignore it, but also every
    // record after it).
    if (::ftruncate(fd_, static_cast<off_t>(bytes_)) == 0) {
      ::lseek(fd_, static_cast<off_t>(bytes_), SEEK_SET);
    }
    throw;
  }
  bytes_ += data.size();
}

std::uint64_t StateJournal::Bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

}  // namespace edgecarve
