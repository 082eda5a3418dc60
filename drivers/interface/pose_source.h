// The pose boundary: every source of vehicle poses (KITTI OXTS replay, GNSS,
// CAN odometry after fusion) implements PoseSource.
//
// A sample is the pose of the vehicle body frame in the drive's world frame
// (local ENU metres at the source's GeoOrigin). The camera pose at a frame is
// world_from_vehicle(t) * vehicle_from_camera, the extrinsic coming from the
// rig calibration. Samples arrive in non-decreasing time order; a source
// rejects (and counts) samples that would break it.
// Threading: as CameraSource, one owning thread; Counters() and Origin()
// from any thread.
#pragma once

#include <mutex>
#include <optional>
#include <string>

#include "core/common/geo.h"
#include "core/common/pose.h"
#include "drivers/interface/camera_source.h"

namespace edgecarve {

struct PoseSample {
  TimestampNs time_ns = 0;
  Rigid3d world_from_vehicle = Rigid3d::Identity();
  double position_sigma_m = -1.0;  // 1-sigma horizontal accuracy, < 0 when unknown
};

// The world anchor as a source publishes it to other threads: set by the
// source's own thread once known, read from any.
class PublishedOrigin {
 public:
  void Set(const GeoOrigin& origin) {
    std::lock_guard<std::mutex> lock(mutex_);
    origin_ = origin;
  }
  std::optional<GeoOrigin> Get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return origin_;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<GeoOrigin> origin_;
};

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  PoseSource(const PoseSource&) = delete;
  PoseSource& operator=(const PoseSource&) = delete;

  virtual std::string Name() const = 0;
  // Empty string on success, else the reason.
  virtual std::string Start() = 0;
  virtual void Stop() = 0;
  virtual ReadStatus Read(PoseSample* sample, DurationNs timeout_ns) = 0;

  // Geodetic anchor of the world frame, once known (after the first fix for
  // live GNSS without a configured origin; at Start() for replay). Any thread.
  virtual std::optional<GeoOrigin> Origin() const = 0;

  const SourceCounters& Counters() const { return counters_; }

 protected:
  PoseSource() = default;
  SourceCounters counters_;
};

}  // namespace edgecarve
