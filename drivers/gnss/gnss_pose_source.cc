#include "drivers/gnss/gnss_pose_source.h"

#include <cmath>
#include <thread>

#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {

void GnssPoseOptions::Check() const {
  if (origin.valid) {
    CheckSection("origin", origin);
  }
  if (!(min_speed_for_course_mps >= 0))
    throw BadOption("min_speed_for_course_mps", min_speed_for_course_mps, "must be >= 0");
  CheckSection("backoff", backoff);
}

GnssPoseSource::GnssPoseSource(std::unique_ptr<GnssFixStream> stream,
                               const GnssPoseOptions& options)
    : stream_(std::move(stream)),
      options_(options),
      enu_(options.origin),
      backoff_(options.backoff) {
  if (enu_.Anchored()) origin_.Set(enu_.Origin());
}

std::string GnssPoseSource::Start() {
  if (const std::string e = CheckMessage(options_); !e.empty()) return e;
  const std::string err = stream_->Open();
  if (!err.empty()) {
    ++counters_.device_errors;
    return err;
  }
  started_ = connected_ = true;
  return {};
}

void GnssPoseSource::Stop() {
  stream_->Close();
  started_ = connected_ = false;
}

std::optional<GeoOrigin> GnssPoseSource::Origin() const { return origin_.Get(); }

bool GnssPoseSource::Acceptable(const GnssFix& f) const {
  if (f.quality == FixQuality::kNone || f.quality == FixQuality::kManual ||
      f.quality == FixQuality::kDeadReckoning) {
    return false;
  }
  if (static_cast<int>(f.quality) < static_cast<int>(options_.min_quality) &&
      f.quality != FixQuality::kSimulated) {
    return false;
  }
  return std::isfinite(f.latitude_deg) && std::isfinite(f.longitude_deg) &&
         std::isfinite(f.altitude_msl_m);
}

ReadStatus GnssPoseSource::Read(PoseSample* sample, DurationNs timeout_ns) {
  if (!started_) return ReadStatus::kLost;
  const TimestampNs deadline = MonotonicNowNs() + timeout_ns;
  for (;;) {
    if (!connected_) {
      const TimestampNs now = MonotonicNowNs();
      if (!backoff_.Due(now)) {
        const TimestampNs wake = std::min(deadline, backoff_.DueAt());
        if (wake > now) std::this_thread::sleep_for(std::chrono::nanoseconds(wake - now));
        if (MonotonicNowNs() >= deadline) return ReadStatus::kTimeout;
        continue;
      }
      const std::string err = stream_->Open();
      if (!err.empty()) {
        ++counters_.device_errors;
        backoff_.Failed(MonotonicNowNs());
        EC_LOG(kWarning, "gnss") << "reconnect failed (next in "
                                 << NanosToMillis(backoff_.CurrentDelay()) << " ms): " << err;
        continue;
      }
      connected_ = true;
      ++counters_.reconnects;
      EC_LOG(kInfo, "gnss") << stream_->Name() << ": reconnected";
    }
    GnssFix fix;
    const ReadStatus st = stream_->Next(&fix, std::max<DurationNs>(0, deadline - MonotonicNowNs()));
    if (const std::uint64_t bad = stream_->BadInput(); bad != last_bad_) {
      counters_.bad_input += bad - last_bad_;
      last_bad_ = bad;
    }
    if (st == ReadStatus::kLost) {
      ++counters_.device_errors;
      stream_->Close();
      connected_ = false;
      backoff_.Start(MonotonicNowNs());
      return ReadStatus::kLost;
    }
    if (st != ReadStatus::kOk) return st;
    if (!Acceptable(fix)) continue;
    if (fix.time_ns <= last_time_) {
      ++counters_.bad_input;
      EC_LOG(kWarning, "gnss") << Name() << ": fix time " << FormatCalendarTimestamp(fix.time_ns)
                               << " not after the previous one; skipped";
      continue;
    }
    if (!enu_.Anchored()) {
      enu_.Anchor(fix.latitude_deg, fix.longitude_deg, fix.EllipsoidalHeight());
      origin_.Set(enu_.Origin());
      EC_LOG(kInfo, "gnss") << "world origin at " << fix.latitude_deg << ", " << fix.longitude_deg
                            << ", h " << fix.EllipsoidalHeight() << " m";
    }
    if (std::isfinite(fix.heading_deg)) {
      yaw_ = EnuYawFromHeadingDeg(fix.heading_deg);
    } else if (std::isfinite(fix.course_deg) &&
               fix.speed_mps >= options_.min_speed_for_course_mps) {
      yaw_ = EnuYawFromHeadingDeg(fix.course_deg);
    }
    last_time_ = fix.time_ns;
    sample->time_ns = fix.time_ns;
    sample->world_from_vehicle = Rigid3d::Identity();
    sample->world_from_vehicle.translation() =
        enu_.Forward(fix.latitude_deg, fix.longitude_deg, fix.EllipsoidalHeight());
    sample->world_from_vehicle.linear() = RotationFromRollPitchYaw(0, 0, yaw_);
    sample->position_sigma_m =
        std::isfinite(fix.horizontal_sigma_m) ? fix.horizontal_sigma_m : -1.0;
    ++counters_.delivered;
    return ReadStatus::kOk;
  }
}

}  // namespace edgecarve
