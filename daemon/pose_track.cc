#include "daemon/pose_track.h"

#include <algorithm>

namespace edgecarve {

const char* ToString(PoseLookup result) {
  switch (result) {
    case PoseLookup::kOk:
      return "ok";
    case PoseLookup::kNeedLater:
      return "waiting for a later pose";
    case PoseLookup::kBefore:
      return "before the first pose";
    case PoseLookup::kGap:
      return "pose gap too large";
  }
  return "unknown";
}

void PoseTrack::FeedUntil(PoseQueue& queue, TimestampNs t) {
  while (samples_.empty() || samples_.back().time_ns < t) {
    auto sample = queue.Pop();
    if (!sample) return;
    Add(*sample);
  }
}

bool PoseTrack::Add(const PoseSample& sample) {
  if (!IsValidRigid(sample.world_from_vehicle) ||
      (!samples_.empty() && sample.time_ns < samples_.back().time_ns)) {
    ++rejected_;
    return false;
  }
  samples_.push_back(sample);
  return true;
}

PoseLookup PoseTrack::Lookup(TimestampNs t, Rigid3d* world_from_vehicle) const {
  if (samples_.empty() || samples_.back().time_ns < t) return PoseLookup::kNeedLater;
  if (t < samples_.front().time_ns) return PoseLookup::kBefore;
  // First sample at or after t; the one before it brackets t from below.
  auto after = std::lower_bound(samples_.begin(), samples_.end(), t,
                                [](const PoseSample& s, TimestampNs v) { return s.time_ns < v; });
  if (after->time_ns == t) {
    *world_from_vehicle = after->world_from_vehicle;
    return PoseLookup::kOk;
  }
  const auto before = std::prev(after);
  if (after->time_ns - before->time_ns > max_gap_ns_) return PoseLookup::kGap;
  *world_from_vehicle = InterpolatePose(StampedPose{before->time_ns, before->world_from_vehicle},
                                        StampedPose{after->time_ns, after->world_from_vehicle}, t);
  return PoseLookup::kOk;
}

void PoseTrack::TrimBefore(TimestampNs t) {
  while (samples_.size() >= 2 && samples_[1].time_ns <= t) samples_.pop_front();
}

}  // namespace edgecarve
