// Blocking client of edgecarved's query socket (protocol: daemon/protocol.h).
#pragma once

#include <optional>
#include <string>

#include "core/common/time.h"

namespace edgecarve {

class QueryClient {
 public:
  QueryClient() = default;
  ~QueryClient();
  QueryClient(const QueryClient&) = delete;
  QueryClient& operator=(const QueryClient&) = delete;

  // Connects and reads the VERSION banner; throws InputError naming the path.
  void Connect(const std::string& socket_path, DurationNs timeout_ns);
  const std::string& Banner() const { return banner_; }

  void Send(const std::string& request);  // adds the '\n'; throws InputError
  // Next line without its '\n'; nullopt on timeout; throws on EOF or error.
  std::optional<std::string> ReadLine(DurationNs timeout_ns);
  // Exactly `count` bytes; throws InputError on timeout, EOF or error.
  std::string ReadBytes(std::size_t count, DurationNs timeout_ns);

 private:
  bool Fill(DurationNs timeout_ns);  // false on timeout

  int fd_ = -1;
  std::string path_;
  std::string buffer_;
  std::string banner_;
};

}  // namespace edgecarve
