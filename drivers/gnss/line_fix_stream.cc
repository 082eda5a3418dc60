#include <unistd.h>

#include "core/common/error.h"
#include "core/common/log.h"
#include "drivers/gnss/gnss_stream.h"

namespace edgecarve {

LineFixStream::~LineFixStream() { LineFixStream::Close(); }

void LineFixStream::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  reader_.Reset(-1);
}

void LineFixStream::Adopt(int fd) {
  fd_ = fd;
  reader_.Reset(fd);
}

ReadStatus LineFixStream::Failed(ReadStatus st) {
  EC_LOG(kError, "gnss") << Name() << ": "
                         << (st == ReadStatus::kLost ? "read: " + ErrnoText(reader_.LastErrno())
                                                     : std::string("the other side hung up"))
                         << "; device lost";
  return ReadStatus::kLost;
}

}  // namespace edgecarve
