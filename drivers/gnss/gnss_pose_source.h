// PoseSource from GNSS alone: one sample per fix, position in local ENU,
// yaw from the true heading (HDT) or, when moving, the course over ground.
// Roll and pitch are zero. Use drivers/fusion for CAN odometry on top.
//
// Threading: one owning thread calls Start/Read/Stop; Counters() and
// Origin() from any.
// Loss: Read() returns kLost once when the stream fails, then keeps
// retrying Open() with back-off inside later Read() calls (kTimeout while
// down); each recovery counts in Counters().reconnects.
#pragma once

#include <memory>
#include <optional>

#include "drivers/gnss/enu_frame.h"
#include "drivers/gnss/gnss_stream.h"
#include "drivers/interface/backoff.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

struct GnssPoseOptions {
  GeoOrigin origin;  // fixed world anchor; invalid = the first accepted fix
  FixQuality min_quality = FixQuality::kGps;  // fixes below (or DR/manual) are skipped
  double min_speed_for_course_mps = 1.0;      // course over ground is noise when slower
  BackoffOptions backoff;

  void Check() const;  // throws OptionError
};

class GnssPoseSource final : public PoseSource {
 public:
  GnssPoseSource(std::unique_ptr<GnssFixStream> stream, const GnssPoseOptions& options);

  std::string Name() const override { return stream_->Name(); }
  std::string Start() override;
  void Stop() override;
  ReadStatus Read(PoseSample* sample, DurationNs timeout_ns) override;
  std::optional<GeoOrigin> Origin() const override;

 private:
  bool Acceptable(const GnssFix& fix) const;

  std::unique_ptr<GnssFixStream> stream_;
  GnssPoseOptions options_;
  EnuFrame enu_;
  PublishedOrigin origin_;  // enu_'s anchor, for other threads
  Backoff backoff_;
  bool started_ = false, connected_ = false;
  double yaw_ = 0.0;
  TimestampNs last_time_ = 0;
  std::uint64_t last_bad_ = 0;
};

}  // namespace edgecarve
