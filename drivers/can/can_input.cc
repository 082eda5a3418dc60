#include "drivers/can/can_input.h"

#include "core/common/error.h"
#include "core/common/options.h"

namespace edgecarve {

void SocketCanOptions::Check() const {
  if (interface.empty() || interface.size() > 15)
    throw BadOption("interface", interface, "must be 1..15 characters");
}

void VisitOptions(OptionVisitor& v, SocketCanOptions& o) { v.Field("interface", o.interface); }

CanRawInput::CanRawInput(std::string interface_name, SocketFactory factory)
    : interface_(std::move(interface_name)), factory_(std::move(factory)) {}

std::string CanRawInput::Open() {
  if (reader_) bad_ += reader_->BadRecords();
  reader_.reset();
  try {
    reader_ = std::make_unique<CanSocketReader>(factory_(interface_), interface_);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

ReadStatus CanRawInput::Next(CanFrame* frame, DurationNs timeout_ns) {
  if (!reader_) return ReadStatus::kLost;
  return reader_->Read(frame, timeout_ns);
}

CandumpLogInput::CandumpLogInput(std::string path, std::string interface_filter)
    : path_(std::move(path)), filter_(std::move(interface_filter)) {}

std::string CandumpLogInput::Open() {
  try {
    reader_ = std::make_unique<CandumpLogReader>(path_);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

ReadStatus CandumpLogInput::Next(CanFrame* frame, DurationNs /*timeout_ns*/) {
  if (!reader_) return ReadStatus::kLost;
  CandumpLine line;
  while (reader_->Next(&line)) {
    if (!filter_.empty() && line.interface != filter_) continue;
    *frame = line.frame;
    return ReadStatus::kOk;
  }
  return ReadStatus::kEndOfStream;
}

}  // namespace edgecarve
