#include "daemon/source_threads.h"

#include <algorithm>
#include <chrono>

#include "core/common/log.h"

namespace edgecarve {
namespace {

constexpr DurationNs kFirstBackoffNs = 100 * kNanosPerMilli;
constexpr DurationNs kMaxBackoffNs = 5 * kNanosPerSecond;

// Sleeps up to `ns`, waking early when `stop` turns true. False when stopped.
bool SleepUnlessStopped(DurationNs ns, const std::atomic<bool>& stop) {
  const TimestampNs end = MonotonicNowNs() + ns;
  while (!stop.load()) {
    const DurationNs left = end - MonotonicNowNs();
    if (left <= 0) return true;
    std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<DurationNs>(left, 10'000'000)));
  }
  return false;
}

}  // namespace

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

CameraThread::CameraThread(CameraSource* source, FrameQueue* queue, DurationNs read_timeout_ns)
    : source_(source), queue_(queue), timeout_ns_(read_timeout_ns), name_(source->Name()) {}

CameraThread::~CameraThread() {
  RequestStop();
  Join();
}

void CameraThread::Start() {
  thread_ = std::thread([this] { Run(); });
}

void CameraThread::Join() {
  if (thread_.joinable()) thread_.join();
}

bool CameraThread::Reconnect() {
  state_ = SourceState::kReconnecting;
  DurationNs backoff = kFirstBackoffNs;
  source_->Stop();
  while (SleepUnlessStopped(backoff, stop_)) {
    std::string error = source_->Open();
    if (error.empty()) error = source_->Configure();
    if (error.empty()) error = source_->Start();
    if (error.empty()) {
      EC_LOG(kInfo, "camera") << name_ << ": reconnected";
      state_ = SourceState::kRunning;
      return true;
    }
    EC_LOG(kWarning, "camera") << name_ << ": reconnect failed: " << error;
    backoff = std::min(backoff * 2, kMaxBackoffNs);
  }
  return false;
}

void CameraThread::Run() {
  state_ = SourceState::kRunning;
  while (!stop_.load()) {
    Frame* frame = queue_->Acquire(timeout_ns_);
    if (frame == nullptr) continue;  // lossless mode: the core is behind
    const ReadStatus status = source_->Read(frame, timeout_ns_);
    if (status == ReadStatus::kOk) {
      while (!queue_->Publish(timeout_ns_)) {
        // Drop mode returns at once (counted); lossless waits for the core.
        if (!queue_->Lossless() || stop_.load()) break;
      }
    } else if (status == ReadStatus::kEndOfStream) {
      state_ = SourceState::kEnded;
      EC_LOG(kInfo, "camera") << name_ << ": end of stream";
      break;
    } else if (status == ReadStatus::kLost) {
      EC_LOG(kWarning, "camera") << name_ << ": device lost, reconnecting";
      if (!Reconnect()) break;
    }
  }
  queue_->CloseProducer();
  source_->Stop();
  if (state_ != SourceState::kEnded) state_ = SourceState::kStopped;
}

PoseThread::PoseThread(PoseSource* source, PoseQueue* queue, DurationNs read_timeout_ns)
    : source_(source), queue_(queue), timeout_ns_(read_timeout_ns), name_(source->Name()) {}

PoseThread::~PoseThread() {
  RequestStop();
  Join();
}

void PoseThread::Start() {
  thread_ = std::thread([this] { Run(); });
}

void PoseThread::Join() {
  if (thread_.joinable()) thread_.join();
}

void PoseThread::Run() {
  state_ = SourceState::kRunning;
  DurationNs backoff = kFirstBackoffNs;
  while (!stop_.load()) {
    PoseSample sample;
    const ReadStatus status = source_->Read(&sample, timeout_ns_);
    if (status == ReadStatus::kOk) {
      backoff = kFirstBackoffNs;
      while (!queue_->Push(sample, timeout_ns_)) {
        // Drop mode returns at once with the overflow counted; lossless waits.
        if (!queue_->Lossless() || stop_.load()) break;
      }
    } else if (status == ReadStatus::kEndOfStream) {
      state_ = SourceState::kEnded;
      EC_LOG(kInfo, "poses") << name_ << ": end of stream";
      break;
    } else if (status == ReadStatus::kLost) {
      state_ = SourceState::kReconnecting;
      EC_LOG(kWarning, "poses") << name_ << ": source lost, restarting";
      source_->Stop();
      if (!SleepUnlessStopped(backoff, stop_)) break;
      backoff = std::min(backoff * 2, kMaxBackoffNs);
      const std::string error = source_->Start();
      if (error.empty()) {
        state_ = SourceState::kRunning;
      } else {
        EC_LOG(kWarning, "poses") << name_ << ": restart failed: " << error;
      }
    }
  }
  queue_->CloseProducer();
  source_->Stop();
  if (state_ != SourceState::kEnded) state_ = SourceState::kStopped;
}

}  // namespace edgecarve
