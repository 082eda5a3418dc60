// The core thread's view of one pose source: the recent samples, fed from the
// source's queue only as far as needed, and interpolation at a frame's time.
//
// Samples must be finite, valid rigid transforms in non-decreasing time
// order; others are rejected and counted (never stored). Only samples at or
// after the oldest time still to be looked up are kept, so memory is bounded
// by the pose rate times the frame lag.
// Threading: owned by the core thread.
#pragma once

#include <cstdint>
#include <deque>

#include "daemon/pose_queue.h"

namespace edgecarve {

enum class PoseLookup {
  kOk,
  kNeedLater,  // no sample at or after t yet: wait for the source
  kBefore,     // t precedes every sample kept: never answerable
  kGap,        // the samples around t are farther apart than the maximum gap
};
const char* ToString(PoseLookup result);

class PoseTrack {
 public:
  explicit PoseTrack(DurationNs max_gap_ns) : max_gap_ns_(max_gap_ns) {}

  // Moves samples from the queue until one at or after t is held (the rest
  // stay queued, which bounds how far a source can run ahead).
  void FeedUntil(PoseQueue& queue, TimestampNs t);
  // Adds one sample directly (tests, and FeedUntil). False when rejected.
  bool Add(const PoseSample& sample);

  // world_from_vehicle at t, interpolated between the samples around it.
  PoseLookup Lookup(TimestampNs t, Rigid3d* world_from_vehicle) const;
  // Forgets samples no longer needed for times >= t (keeps one before t).
  void TrimBefore(TimestampNs t);

  std::size_t Size() const { return samples_.size(); }
  std::uint64_t Rejected() const { return rejected_; }
  TimestampNs LatestTime() const { return samples_.empty() ? INT64_MIN : samples_.back().time_ns; }

 private:
  DurationNs max_gap_ns_;
  std::deque<PoseSample> samples_;
  std::uint64_t rejected_ = 0;
};

}  // namespace edgecarve
