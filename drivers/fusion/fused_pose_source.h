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

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/common/stats_fields.h"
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
  // Skip (and report) malformed DBC lines instead of refusing the file;
  // the mapping still fails if it names a skipped signal.
  bool lenient_dbc = false;

  void Check(bool has_can) const;  // throws OptionError
};

// Copies of the inputs' counters, refreshed by the owning thread at every
// Read() so that status readers on other threads see them without locks.
// Each group is listed once (core/common/stats_fields.h); its names are the
// keys of the group's object in the daemon's STATS "inputs".
#define EDGECARVE_FUSED_GNSS_FIELDS(X) \
  X(std::uint64_t, bad_input, kState, "corrupt sentences, bad checksums")
#define EDGECARVE_FUSED_CAN_FIELDS(X)                                         \
  X(std::uint64_t, frames, kState, "frames read")                             \
  X(std::uint64_t, unknown_ids, kState, "frames whose id is not in the DBC")  \
  X(std::uint64_t, short_frames, kState,                                      \
    "frames with fewer bytes than a mapped signal needs, or RTR")             \
  X(std::uint64_t, bad_values, kState, "values non-finite after scaling")     \
  X(std::uint64_t, bad_input, kState, "malformed log lines / socket records") \
  X(std::uint64_t, odometry, kState, "odometry measurements produced")
#define EDGECARVE_FUSED_FUSION_FIELDS(X)                                       \
  X(std::uint64_t, fixes_used, kState, "GNSS fixes the filter used")           \
  X(std::uint64_t, odometry_used, kState, "odometry samples the filter used")  \
  X(std::uint64_t, ins_used, kState, "INS samples the filter used")            \
  X(std::uint64_t, rejected, kState,                                           \
    "inputs rejected: NaN, implausible, backwards, jumps, quality")            \
  X(std::uint64_t, reanchors, kState, "times the filter re-anchored on a fix") \
  X(std::uint64_t, outputs, kState, "poses delivered")

struct FusedPoseStats {
  struct Gnss {
    EDGECARVE_FUSED_GNSS_FIELDS(EDGECARVE_STATS_ATOMIC)
  } gnss;
  struct Can {
    EDGECARVE_FUSED_CAN_FIELDS(EDGECARVE_STATS_ATOMIC)
  } can;
  struct Fusion {
    EDGECARVE_FUSED_FUSION_FIELDS(EDGECARVE_STATS_ATOMIC)
  } fusion;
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
  std::optional<GeoOrigin> Origin() const override { return origin_.Get(); }  // any thread

  const FusionCounters& FusionStats() const { return filter_.Counters(); }
  const FusionFilter& Filter() const { return filter_; }
  const CanDecoderCounters* CanStats() const { return decoder_ ? &decoder_->Counters() : nullptr; }
  // Any thread.
  const FusedPoseStats& Stats() const { return stats_; }
  // Malformed DBC lines skipped in lenient mode ("file:line: reason"); set
  // at construction, immutable afterwards.
  const std::vector<std::string>& DbcErrors() const { return dbc_errors_; }
  bool HasGnss() const { return gnss_ != nullptr; }
  bool HasCan() const { return can_ != nullptr; }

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
  void PublishStats();
  ReadStatus ReadInputs(PoseSample* sample, DurationNs timeout_ns);

  std::unique_ptr<GnssFixStream> gnss_;
  std::unique_ptr<CanFrameInput> can_;
  FusedPoseOptions options_;
  std::optional<CanOdometryDecoder> decoder_;
  FusionFilter filter_;
  PublishedOrigin origin_;  // filter_'s anchor, for other threads
  bool origin_published_ = false;
  Input gnss_in_, can_in_;
  bool started_ = false;
  std::vector<std::string> dbc_errors_;
  FusedPoseStats stats_;
};

}  // namespace edgecarve
