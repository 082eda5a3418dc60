#include "daemon/state/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <streambuf>
#include <vector>

#include "core/common/error.h"

namespace edgecarve {
namespace {

// A std::streambuf writing to a file descriptor, so the stream's bytes can be
// fsync'ed (std::ofstream cannot).
class FdWriteBuffer : public std::streambuf {
 public:
  explicit FdWriteBuffer(int fd) : fd_(fd), buffer_(1 << 16) {
    setp(buffer_.data(), buffer_.data() + buffer_.size());
  }
  int error() const { return error_; }

 protected:
  int_type overflow(int_type c) override {
    if (!Flush()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return Flush() ? 0 : -1; }

 private:
  bool Flush() {
    const char* data = pbase();
    std::size_t left = static_cast<std::size_t>(pptr() - pbase());
    while (left > 0) {
      const ssize_t n = ::write(fd_, data, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      data += n;
      left -= static_cast<std::size_t>(n);
    }
    setp(buffer_.data(), buffer_.data() + buffer_.size());
    return true;
  }

  int fd_;
  std::vector<char> buffer_;
  int error_ = 0;
};

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what, int error) {
  throw InputError(path.string(), what + ": " + ErrnoText(error));
}

}  // namespace

bool IsAbandonedTemporary(const std::string& name) {
  const std::size_t at = name.rfind(".tmp.");
  if (name.empty() || name[0] != '.' || at == std::string::npos) return false;
  const std::string digits = name.substr(at + 5);
  if (digits.empty() || digits.size() > 9 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  const auto owner = static_cast<pid_t>(std::stol(digits));
  return owner > 0 && owner != ::getpid() && ::kill(owner, 0) != 0 && errno == ESRCH;
}

void SyncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail(dir, "cannot open directory for fsync", errno);
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) Fail(dir, "fsync of directory failed", error);
}

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write) {
  const std::filesystem::path dir = path.parent_path().empty() ? "." : path.parent_path();
  const std::filesystem::path tmp =
      dir / ("." + path.filename().string() + ".tmp." + std::to_string(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) Fail(tmp, "cannot create", errno);
  int error = 0;
  std::string what;
  FdWriteBuffer buffer(fd);
  try {
    std::ostream out(&buffer);
    write(out);
    out.flush();
    if (!out || buffer.error() != 0) {
      error = buffer.error() != 0 ? buffer.error() : EIO;
      what = "write failed";
    } else if (::fsync(fd) != 0) {
      error = errno;
      what = "fsync failed";
    }
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    // A writer that gives up on a failed stream says only that; the errno of
    // the failed write(2) (ENOSPC, EFBIG, EIO...) is what the log needs.
    if (buffer.error() != 0) Fail(tmp, "write failed", buffer.error());
    throw;
  }
  if (::close(fd) != 0 && error == 0) {
    error = errno;
    what = "close failed";
  }
  if (error == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) {
    error = errno;
    what = "rename to " + path.string() + " failed";
  }
  if (error != 0) {
    ::unlink(tmp.c_str());
    Fail(tmp, what, error);
  }
  SyncDirectory(dir);
}

void ReplaceSymlinkAtomically(const std::filesystem::path& link, const std::string& target) {
  const std::filesystem::path dir = link.parent_path().empty() ? "." : link.parent_path();
  const std::filesystem::path tmp =
      dir / ("." + link.filename().string() + ".tmp." + std::to_string(::getpid()));
  ::unlink(tmp.c_str());
  if (::symlink(target.c_str(), tmp.c_str()) != 0) Fail(tmp, "symlink failed", errno);
  if (::rename(tmp.c_str(), link.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    Fail(link, "rename of symlink failed", error);
  }
  SyncDirectory(dir);
}

}  // namespace edgecarve
