// Where CAN frames come from: a live CAN_RAW socket or a candump log. Both
// feed the same decoder (CanOdometryDecoder), so replay and live share a path.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "core/common/options.h"
#include "drivers/can/can_frame.h"
#include "drivers/can/can_socket.h"
#include "drivers/can/candump_log.h"
#include "drivers/interface/camera_source.h"

namespace edgecarve {

// The socketcan backend's options.
struct SocketCanOptions {
  std::string interface = "can0";

  void Check() const;  // throws OptionError
};

void VisitOptions(OptionVisitor& v, SocketCanOptions& o);

class CanFrameInput {
 public:
  virtual ~CanFrameInput() = default;
  virtual std::string Name() const = 0;
  virtual std::string Open() = 0;  // empty on success, else the reason
  virtual void Close() = 0;
  // kOk, kTimeout, kEndOfStream (log done) or kLost (socket failed).
  virtual ReadStatus Next(CanFrame* frame, DurationNs timeout_ns) = 0;
  virtual int PollFd() const = 0;  // -1 when there is nothing to poll (files)
  virtual std::uint64_t BadInput() const = 0;
};

// A CAN_RAW socket on an interface ("can0"). The socket factory defaults to
// OpenCanRawSocket; tests substitute one end of a socketpair.
class CanRawInput final : public CanFrameInput {
 public:
  using SocketFactory = std::function<int(const std::string& interface_name)>;
  explicit CanRawInput(std::string interface_name, SocketFactory factory = OpenCanRawSocket);

  std::string Name() const override { return "can:" + interface_; }
  std::string Open() override;
  void Close() override { reader_.reset(); }
  ReadStatus Next(CanFrame* frame, DurationNs timeout_ns) override;
  int PollFd() const override { return reader_ ? reader_->Fd() : -1; }
  std::uint64_t BadInput() const override { return bad_ + (reader_ ? reader_->BadRecords() : 0); }

 private:
  std::string interface_;
  SocketFactory factory_;
  std::unique_ptr<CanSocketReader> reader_;
  std::uint64_t bad_ = 0;  // from closed readers
};

// Frames of a candump log, optionally only those of one logged interface.
class CandumpLogInput final : public CanFrameInput {
 public:
  explicit CandumpLogInput(std::string path, std::string interface_filter = "");

  std::string Name() const override { return "candump:" + path_; }
  std::string Open() override;
  void Close() override { reader_.reset(); }
  ReadStatus Next(CanFrame* frame, DurationNs timeout_ns) override;
  int PollFd() const override { return -1; }
  std::uint64_t BadInput() const override { return reader_ ? reader_->BadLines() : 0; }

 private:
  std::string path_, filter_;
  std::unique_ptr<CandumpLogReader> reader_;
};

}  // namespace edgecarve
