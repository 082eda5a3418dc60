#include "drivers/fusion/fused_pose_source.h"

#include <poll.h>

#include <thread>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {

void FusedPoseOptions::Check(bool has_can) const {
  CheckSection("fusion", fusion);
  if (has_can) CheckSection("can", can);
  CheckSection("backoff", backoff);
}

FusedPoseSource::FusedPoseSource(std::unique_ptr<GnssFixStream> gnss,
                                 std::unique_ptr<CanFrameInput> can,
                                 const FusedPoseOptions& options)
    : gnss_(std::move(gnss)), can_(std::move(can)), options_(options), filter_(options.fusion) {
  if (!gnss_ && !can_) throw InputError("fusion", "needs a GNSS stream, a CAN input or both");
  options.Check(can_ != nullptr);
  if (can_) {
    decoder_.emplace(
        DbcDatabase::Load(options.can.dbc_path, options.lenient_dbc ? &dbc_errors_ : nullptr),
        options.can);
    for (const std::string& e : dbc_errors_) {
      EC_LOG(kError, "can") << "DBC line skipped: " << e;
    }
  }
  gnss_in_.present = gnss_ != nullptr;
  can_in_.present = can_ != nullptr;
  gnss_in_.backoff = can_in_.backoff = Backoff(options.backoff);
  if (const auto origin = filter_.Origin()) {
    origin_.Set(*origin);
    origin_published_ = true;
  }
}

std::string FusedPoseSource::Name() const {
  std::string n = "fusion(";
  if (gnss_) n += gnss_->Name();
  if (gnss_ && can_) n += " + ";
  if (can_) n += can_->Name();
  return n + ")";
}

std::string FusedPoseSource::Start() {
  if (gnss_) {
    if (std::string e = gnss_->Open(); !e.empty()) {
      ++counters_.device_errors;
      return e;
    }
    gnss_in_.connected = true;
  }
  if (can_) {
    if (std::string e = can_->Open(); !e.empty()) {
      ++counters_.device_errors;
      if (gnss_) gnss_->Close();
      gnss_in_.connected = false;
      return e;
    }
    can_in_.connected = true;
  }
  started_ = true;
  return {};
}

void FusedPoseSource::Stop() {
  if (gnss_) gnss_->Close();
  if (can_) can_->Close();
  gnss_in_.connected = can_in_.connected = false;
  started_ = false;
}

TimestampNs FusedPoseSource::TimeOf(const Item& item) {
  return std::visit([](const auto& m) { return m.time_ns; }, item);
}

void FusedPoseSource::Feed(const Item& item) {
  if (const auto* f = std::get_if<GnssFix>(&item)) {
    filter_.AddFix(*f);
  } else if (const auto* o = std::get_if<OdometryMeasurement>(&item)) {
    filter_.AddOdometry(*o);
  } else {
    filter_.AddIns(std::get<InsMeasurement>(item));
  }
}

void FusedPoseSource::Reconnect(Input& in, bool is_gnss, TimestampNs now) {
  if (!in.backoff.Due(now)) return;
  const std::string err = is_gnss ? gnss_->Open() : can_->Open();
  if (!err.empty()) {
    ++counters_.device_errors;
    in.backoff.Failed(now);
    EC_LOG(kWarning, "fusion") << "reconnect failed (next in "
                               << NanosToMillis(in.backoff.CurrentDelay()) << " ms): " << err;
    return;
  }
  in.connected = true;
  ++counters_.reconnects;
  EC_LOG(kInfo, "fusion") << (is_gnss ? gnss_->Name() : can_->Name()) << ": reconnected";
}

bool FusedPoseSource::Fill(Input& in, bool is_gnss) {
  if (!in.present || in.ended) return false;
  if (in.lookahead) return true;
  if (in.extra) {
    in.lookahead = *in.extra;
    in.extra.reset();
    return true;
  }
  if (!in.connected) {
    Reconnect(in, is_gnss, MonotonicNowNs());
    if (!in.connected) return false;
  }
  for (;;) {
    ReadStatus st;
    if (is_gnss) {
      GnssFix fix;
      st = gnss_->Next(&fix, 0);
      if (st == ReadStatus::kOk) in.lookahead = fix;
    } else {
      CanFrame frame;
      st = can_->Next(&frame, 0);
      if (st == ReadStatus::kOk) {
        const CanDecoded d = decoder_->Decode(frame);
        if (d.odometry) {
          in.lookahead = *d.odometry;
          if (d.ins) in.extra = *d.ins;
        } else if (d.ins) {
          in.lookahead = *d.ins;
        } else {
          continue;  // a frame carrying nothing we use
        }
      }
    }
    const std::uint64_t bad = is_gnss ? gnss_->BadInput() : can_->BadInput();
    if (bad > in.last_bad) counters_.bad_input += bad - in.last_bad;
    in.last_bad = bad;
    if (st == ReadStatus::kOk) return true;
    if (st == ReadStatus::kEndOfStream) {
      in.ended = true;
      return false;
    }
    if (st == ReadStatus::kLost) {
      ++counters_.device_errors;
      (is_gnss ? static_cast<void>(gnss_->Close()) : static_cast<void>(can_->Close()));
      in.connected = false;
      in.backoff.Start(MonotonicNowNs());
    }
    return false;
  }
}

void FusedPoseSource::PublishStats() {
  constexpr auto kRelaxed = std::memory_order_relaxed;
  stats_.gnss.bad_input.store(gnss_ ? gnss_in_.last_bad : 0, kRelaxed);
  stats_.can.bad_input.store(can_ ? can_in_.last_bad : 0, kRelaxed);
  if (decoder_) {
    const CanDecoderCounters& d = decoder_->Counters();
    stats_.can.frames.store(d.frames, kRelaxed);
    stats_.can.unknown_ids.store(d.unknown_ids, kRelaxed);
    stats_.can.short_frames.store(d.short_frames, kRelaxed);
    stats_.can.bad_values.store(d.bad_values, kRelaxed);
    stats_.can.odometry.store(d.odometry, kRelaxed);
  }
  const FusionCounters& f = filter_.Counters();
  stats_.fusion.fixes_used.store(f.fixes_used, kRelaxed);
  stats_.fusion.odometry_used.store(f.odometry_used, kRelaxed);
  stats_.fusion.ins_used.store(f.ins_used, kRelaxed);
  stats_.fusion.rejected.store(f.rejected_nan + f.rejected_implausible + f.rejected_backwards +
                                   f.rejected_jumps + f.rejected_quality,
                               kRelaxed);
  stats_.fusion.reanchors.store(f.reanchors, kRelaxed);
  stats_.fusion.outputs.store(f.outputs, kRelaxed);
}

ReadStatus FusedPoseSource::Read(PoseSample* sample, DurationNs timeout_ns) {
  const ReadStatus st = ReadInputs(sample, timeout_ns);
  // Published before the first pose leaves this thread, so whoever gets a
  // pose can get its anchor.
  if (!origin_published_) {
    if (const auto origin = filter_.Origin()) {
      origin_.Set(*origin);
      origin_published_ = true;
    }
  }
  PublishStats();
  return st;
}

ReadStatus FusedPoseSource::ReadInputs(PoseSample* sample, DurationNs timeout_ns) {
  if (!started_) return ReadStatus::kLost;
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  for (;;) {
    if (filter_.PopOutput(sample)) {
      ++counters_.delivered;
      return ReadStatus::kOk;
    }
    const bool g = Fill(gnss_in_, true), c = Fill(can_in_, false);
    if (g || c) {
      // Earliest first, so logs merge in time order.
      Input& in = (g && c) ? (TimeOf(*gnss_in_.lookahead) <= TimeOf(*can_in_.lookahead) ? gnss_in_
                                                                                        : can_in_)
                           : (g ? gnss_in_ : can_in_);
      Feed(*in.lookahead);
      in.lookahead.reset();
      continue;
    }
    const bool gnss_done = !gnss_in_.present || gnss_in_.ended;
    const bool can_done = !can_in_.present || can_in_.ended;
    if (gnss_done && can_done) {
      filter_.Flush();
      if (filter_.PopOutput(sample)) {
        ++counters_.delivered;
        return ReadStatus::kOk;
      }
      return ReadStatus::kEndOfStream;
    }
    const TimestampNs now = MonotonicNowNs();
    if (now >= deadline) return ReadStatus::kTimeout;
    pollfd fds[2];
    nfds_t n = 0;
    if (gnss_in_.connected && gnss_->PollFd() >= 0) fds[n++] = {gnss_->PollFd(), POLLIN, 0};
    if (can_in_.connected && can_->PollFd() >= 0) fds[n++] = {can_->PollFd(), POLLIN, 0};
    DurationNs wait = deadline - now;
    // Wake for a due reconnect attempt too.
    for (const Input* in : {&gnss_in_, &can_in_}) {
      if (in->present && !in->connected && !in->ended) {
        wait = std::min<DurationNs>(wait, std::max<DurationNs>(0, in->backoff.DueAt() - now));
      }
    }
    const int ms = static_cast<int>((wait + kNanosPerMilli - 1) / kNanosPerMilli);
    if (n == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::max(ms, 1)));
    } else if (poll(fds, n, ms) < 0 && errno != EINTR) {
      EC_LOG(kError, "fusion") << "poll: " << ErrnoText(errno);
      return ReadStatus::kLost;
    }
  }
}

}  // namespace edgecarve
