#include "daemon/source_threads.h"

#include <chrono>

#include "core/common/log.h"

namespace edgecarve {

const char* ToString(SourceState state) {
  switch (state) {
    case SourceState::kStarting:
      return "starting";
    case SourceState::kRunning:
      return "running";
    case SourceState::kReconnecting:
      return "reconnecting";
    case SourceState::kEnded:
      return "ended";
    case SourceState::kStopped:
      return "stopped";
  }
  return "unknown";
}

SourceThread::SourceThread(std::string name, const char* log_tag, DurationNs read_timeout_ns)
    : timeout_ns_(read_timeout_ns), name_(std::move(name)), log_tag_(log_tag) {}

SourceThread::~SourceThread() = default;

void SourceThread::StopAndJoin() {
  RequestStop();
  Join();
}

void SourceThread::Start() {
  thread_ = std::thread([this] { Run(); });
}

void SourceThread::Join() {
  if (thread_.joinable()) thread_.join();
}

void SourceThread::Run() {
  state_ = SourceState::kRunning;
  while (!stop_.load()) {
    const ReadStatus status = Step();
    if (status == ReadStatus::kOk) {
      if (state_.load() == SourceState::kReconnecting) {
        EC_LOG(kInfo, log_tag_) << name_ << ": delivering again";
        state_ = SourceState::kRunning;
      }
    } else if (status == ReadStatus::kEndOfStream) {
      state_ = SourceState::kEnded;
      EC_LOG(kInfo, log_tag_) << name_ << ": end of stream";
      break;
    } else if (status == ReadStatus::kLost) {
      if (state_.load() != SourceState::kReconnecting) {
        EC_LOG(kWarning, log_tag_) << name_ << ": device lost; the driver re-opens it";
        state_ = SourceState::kReconnecting;
      }
      // A source that reports the loss again at once must not spin.
      std::this_thread::sleep_for(std::chrono::nanoseconds(timeout_ns_));
    }
  }
  Finish();
  if (state_ != SourceState::kEnded) state_ = SourceState::kStopped;
}

CameraThread::CameraThread(CameraSource* source, FrameQueue* queue, DurationNs read_timeout_ns)
    : SourceThread(source->Name(), "camera", read_timeout_ns), source_(source), queue_(queue) {}

ReadStatus CameraThread::Step() {
  Frame* frame = queue_->Acquire(timeout_ns_);
  if (frame == nullptr) return ReadStatus::kTimeout;  // lossless mode: the core is behind
  const ReadStatus status = source_->Read(frame, timeout_ns_);
  if (status == ReadStatus::kOk) {
    std::uint64_t sequence = frame->sequence + sequence_offset_;
    if (have_sequence_ && sequence <= last_sequence_) {
      sequence_offset_ = last_sequence_ + 1 - frame->sequence;
      sequence = last_sequence_ + 1;
      EC_LOG(kInfo, "camera") << Name() << ": frame numbering restarted; continuing at "
                              << sequence;
    }
    frame->sequence = sequence;
    last_sequence_ = sequence;
    have_sequence_ = true;
    while (!queue_->Publish(timeout_ns_)) {
      // Drop mode returns at once (counted); lossless waits for the core.
      if (!queue_->Lossless() || Stopping()) break;
    }
  }
  return status;
}

void CameraThread::Finish() {
  queue_->CloseProducer();
  source_->Stop();
}

PoseThread::PoseThread(PoseSource* source, PoseQueue* queue, DurationNs read_timeout_ns)
    : SourceThread(source->Name(), "poses", read_timeout_ns), source_(source), queue_(queue) {}

ReadStatus PoseThread::Step() {
  PoseSample sample;
  const ReadStatus status = source_->Read(&sample, timeout_ns_);
  if (status == ReadStatus::kOk) {
    while (!queue_->Push(sample, timeout_ns_)) {
      // Drop mode returns at once with the overflow counted; lossless waits.
      if (!queue_->Lossless() || Stopping()) break;
    }
  }
  return status;
}

void PoseThread::Finish() {
  queue_->CloseProducer();
  source_->Stop();
}

}  // namespace edgecarve
