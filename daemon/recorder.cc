#include "daemon/recorder.h"

#include <sys/resource.h>
#include <unistd.h>

#include "core/common/log.h"

namespace edgecarve {
namespace {

// A warning for the first drop of a kind, then one per this many.
constexpr std::uint64_t kWarnEvery = 100;

bool Warn(std::uint64_t count) { return count == 1 || count % kWarnEvery == 0; }

}  // namespace

Recorder::Recorder(const RecordOptions& options, std::unique_ptr<FrameRecordSink> sink,
                   std::uint64_t bytes_at_start, std::string dir)
    : options_(options), dir_(std::move(dir)), sink_(std::move(sink)) {
  options_.Check();
  counters_.bytes.store(bytes_at_start, std::memory_order_relaxed);
}

Recorder::~Recorder() { Finish(); }

void Recorder::Start() {
  thread_ = std::thread([this] { Run(); });
}

void Recorder::Offer(const Frame& frame, const Rigid3d& world_from_vehicle) {
  const std::uint64_t offered = counters_.offered.fetch_add(1, std::memory_order_relaxed) + 1;
  if (limit_reached_.load(std::memory_order_relaxed) || stopped_.load(std::memory_order_relaxed)) {
    counters_.dropped_after_limit.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  std::unique_ptr<Slot> slot;
  bool full = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    full = queue_.size() >= static_cast<std::size_t>(options_.queue_frames);
    if (!full && !free_.empty()) {
      slot = std::move(free_.back());
      free_.pop_back();
    }
  }
  if (full) {  // logged outside the lock: the recorder thread never waits on a log line
    const std::uint64_t dropped =
        counters_.dropped_queue_full.fetch_add(1, std::memory_order_relaxed) + 1;
    if (Warn(dropped)) {
      EC_LOG(kWarning, "record") << "the disk does not keep up: frame " << frame.sequence
                                 << " not recorded (" << dropped << " of " << offered
                                 << " frames dropped so far); mapping is not affected";
    }
    return;
  }
  if (!slot) slot = std::make_unique<Slot>();
  // The copy reuses the slot's pixel buffer: no allocation once warm.
  slot->frame.time_ns = frame.time_ns;
  slot->frame.sequence = frame.sequence;
  slot->frame.image.width = frame.image.width;
  slot->frame.image.height = frame.image.height;
  slot->frame.image.pixels.assign(frame.image.pixels.begin(), frame.image.pixels.end());
  slot->world_from_vehicle = world_from_vehicle;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(slot));
    counters_.queue_depth.store(queue_.size(), std::memory_order_relaxed);
  }
  ready_.notify_one();
}

void Recorder::OfferLine(RawLog log, std::string line) {
  if (limit_reached_.load(std::memory_order_relaxed) || stopped_.load(std::memory_order_relaxed)) {
    counters_.lines_dropped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  bool full = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    full = lines_.size() >= static_cast<std::size_t>(options_.queue_lines);
    if (!full) lines_.emplace_back(log, std::move(line));
  }
  if (full) {
    const std::uint64_t dropped =
        counters_.lines_dropped.fetch_add(1, std::memory_order_relaxed) + 1;
    if (Warn(dropped)) {
      EC_LOG(kWarning, "record") << "the disk does not keep up: raw " << RawLogFile(log)
                                 << " line not recorded (" << dropped << " dropped so far)";
    }
    return;
  }
  ready_.notify_one();
}

void Recorder::WriteLines(std::unique_lock<std::mutex>& lock) {
  std::deque<std::pair<RawLog, std::string>> lines;
  lines.swap(lines_);
  lock.unlock();
  for (RawLog log : {RawLog::kCan, RawLog::kGnss}) {
    std::string batch;
    std::uint64_t count = 0;
    for (const auto& [which, line] : lines) {
      if (which != log) continue;
      batch += line;
      ++count;
    }
    if (count == 0) continue;
    const std::uint64_t bytes = counters_.bytes.load(std::memory_order_relaxed);
    if (limit_reached_.load(std::memory_order_relaxed) || !RoomOnDisk() ||
        (options_.max_bytes > 0 &&
         bytes + batch.size() > static_cast<std::uint64_t>(options_.max_bytes))) {
      counters_.lines_dropped.fetch_add(count, std::memory_order_relaxed);
      continue;
    }
    std::uint64_t added = 0;
    const std::string failed = sink_->AppendLines(log, batch, &added);
    if (!failed.empty()) {
      const std::uint64_t before =
          counters_.lines_dropped.fetch_add(count, std::memory_order_relaxed);
      if (before == 0 || (before + count) / kWarnEvery != before / kWarnEvery) {
        EC_LOG(kWarning, "record") << count << " raw lines not recorded: " << failed;
      }
      continue;
    }
    counters_.bytes.fetch_add(added, std::memory_order_relaxed);
    counters_.lines_recorded.fetch_add(count, std::memory_order_relaxed);
  }
  lock.lock();
}

void Recorder::Finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finish_ = true;
  }
  ready_.notify_one();
  if (thread_.joinable()) thread_.join();
  stopped_.store(true);
}

const char* Recorder::State() const {
  if (limit_reached_.load()) return "limit_reached";
  if (stopped_.load()) return "stopped";
  return "recording";
}

nlohmann::json Recorder::Json() const {
  nlohmann::json json;
  const RecordCounters& from = counters_;
  EDGECARVE_RECORD_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
  json["dir"] = dir_;
  json["state"] = State();
  json["max_bytes"] = options_.max_bytes;
  json["min_free_mb"] = options_.min_free_mb;
  json["queue_frames"] = options_.queue_frames;
  json["queue_lines"] = options_.queue_lines;
  return json;
}

void Recorder::SetOrigin(const GeoOrigin& origin) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_origin_ = origin;
  }
  ready_.notify_one();
}

void Recorder::Run() {
  // Recording is background work, below the core and the drivers (as the
  // snapshots): on a busy computer its queue fills and drops frames instead
  // of taking CPU from mapping.
  setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 10);
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    ready_.wait(
        lock, [this] { return finish_ || pending_origin_ || !queue_.empty() || !lines_.empty(); });
    if (pending_origin_) {  // before the frames queued after it
      const GeoOrigin origin = *pending_origin_;
      pending_origin_.reset();
      lock.unlock();
      if (const std::string failed = sink_->SetOrigin(origin); !failed.empty()) {
        EC_LOG(kError, "record") << dir_ << ": the origin is not in the recording: " << failed;
      }
      lock.lock();
      continue;
    }
    if (!lines_.empty()) WriteLines(lock);  // small: before the next frame
    if (queue_.empty()) {
      if (finish_ && lines_.empty()) return;  // everything queued is written
      continue;
    }
    std::unique_ptr<Slot> slot = std::move(queue_.front());
    queue_.pop_front();
    counters_.queue_depth.store(queue_.size(), std::memory_order_relaxed);
    lock.unlock();
    Write(*slot);
    lock.lock();
    free_.push_back(std::move(slot));
  }
}

bool Recorder::RoomOnDisk() {
  if (options_.min_free_mb <= 0) return true;
  const std::optional<std::uint64_t> free = sink_->FreeBytes();
  return !free || *free >= static_cast<std::uint64_t>(options_.min_free_mb) << 20;
}

void Recorder::Write(Slot& slot) {
  if (limit_reached_.load(std::memory_order_relaxed)) {
    counters_.dropped_after_limit.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint64_t bytes = counters_.bytes.load(std::memory_order_relaxed);
  // The next frame is about as large as the last one: stop before it would
  // take the recording past the limit.
  if (options_.max_bytes > 0 &&
      bytes + last_frame_bytes_ > static_cast<std::uint64_t>(options_.max_bytes)) {
    limit_reached_.store(true);
    counters_.dropped_after_limit.fetch_add(1, std::memory_order_relaxed);
    EC_LOG(kWarning, "record") << dir_ << ": max_bytes " << options_.max_bytes << " reached after "
                               << counters_.recorded.load(std::memory_order_relaxed) << " frames ("
                               << bytes << " bytes); recording stops, mapping "
                               << "goes on";
    return;
  }
  if (!RoomOnDisk()) {
    const std::uint64_t n = counters_.dropped_low_space.fetch_add(1, std::memory_order_relaxed) + 1;
    if (Warn(n)) {
      EC_LOG(kWarning, "record") << dir_ << ": less than min_free_mb " << options_.min_free_mb
                                 << " MiB free: frame " << slot.frame.sequence << " not recorded ("
                                 << n << " so far); mapping is not affected";
    }
    return;
  }
  std::uint64_t added = 0;
  const std::string failed = sink_->Append(slot.frame, slot.world_from_vehicle, &added);
  if (!failed.empty()) {
    const std::uint64_t n =
        counters_.dropped_write_failed.fetch_add(1, std::memory_order_relaxed) + 1;
    if (Warn(n)) {
      EC_LOG(kWarning, "record") << "frame " << slot.frame.sequence << " not recorded: " << failed
                                 << " (" << n << " write failures so far); mapping is not "
                                 << "affected";
    }
    return;
  }
  last_frame_bytes_ = added;
  counters_.bytes.fetch_add(added, std::memory_order_relaxed);
  counters_.recorded.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace edgecarve
