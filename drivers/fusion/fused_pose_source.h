// PoseSource combining a GNSS fix stream and CAN odometry (and/or an INS on
// CAN) through FusionFilter. Either input may be absent: CAN with an INS
// mapping works alone; GNSS alone works too, but without odometry the poses
// between fixes stand still, so GnssPoseSource suits that setup better.
//
// Threading: the daemon's pose thread owns the source and calls Read();
// Counters() from any thread. Inputs are read without blocking and merged by
// timestamp (so logs replay in order); when nothing is ready the thread
// polls the inputs' descriptors up to the Read() timeout.
// Loss: an input that fails (kLost) is closed and re-opened with back-off;
// the filter dead-reckons on what is left. Each recovery counts as a
// reconnect, each failure as a device error.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "drivers/can/can_input.h"
#include "drivers/can/can_odometry.h"
#include "drivers/fusion/fusion_filter.h"
#include "drivers/gnss/gnss_stream.h"
#include "drivers/interface/backoff.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

struct FusedPoseOptions {
  FusionOptions fusion;
  CanOdometryOptions can;  // used when a CAN input is given
  BackoffOptions backoff;

  std::string Check(bool has_can) const;
};

class FusedPoseSource final : public PoseSource {
 public:
  // gnss and/or can may be null (not both). Throws InputError for a bad
  // configuration or DBC (file:line).
  FusedPoseSource(std::unique_ptr<GnssFixStream> gnss, std::unique_ptr<CanFrameInput> can,
                  const FusedPoseOptions& options);

  std::string Name() const override;
  std::string Start() override;
  void Stop() override;
  ReadStatus Read(PoseSample* sample, DurationNs timeout_ns) override;
  std::optional<GeoOrigin> Origin() const override { return filter_.Origin(); }

  const FusionCounters& FusionStats() const { return filter_.Counters(); }
  const FusionFilter& Filter() const { return filter_; }
  const CanDecoderCounters* CanStats() const { return decoder_ ? &decoder_->Counters() : nullptr; }

 private:
  using Item = std::variant<GnssFix, OdometryMeasurement, InsMeasurement>;
  struct Input {
    bool present = false, connected = false, ended = false;
    std::optional<Item> lookahead;
    std::optional<InsMeasurement> extra;  // a CAN frame can carry odometry and INS
    Backoff backoff;
    std::uint64_t last_bad = 0;
  };

  // Fills in.lookahead without blocking; false when nothing is available.
  bool Fill(Input& in, bool is_gnss);
  void Reconnect(Input& in, bool is_gnss, TimestampNs now);
  static TimestampNs TimeOf(const Item& item);
  void Feed(const Item& item);

  std::unique_ptr<GnssFixStream> gnss_;
  std::unique_ptr<CanFrameInput> can_;
  FusedPoseOptions options_;
  std::optional<CanOdometryDecoder> decoder_;
  FusionFilter filter_;
  Input gnss_in_, can_in_;
  bool started_ = false;
};

}  // namespace edgecarve
