// Backend registration: every source of frames, fixes or CAN frames that the
// daemon can be configured with registers here, by kind (a recorded drive, a
// live camera, a GNSS input, a CAN input), with its name, its options (their
// schema as a list of fields, their defaults and their check) and the factory
// that opens it. The daemon loops over the registrations; it names no backend.
//
// Registration is explicit: each backend library defines
// `void Register<Name>Backend(BackendRegistry&)`, and the build writes the
// calls of the backends it was configured with into one generated function
// (drivers/CMakeLists.txt, EDGECARVE_BACKENDS), so a linker never drops a
// backend the way it drops unreferenced static initialisers.
//
// Options are type-erased: a BackendOptions holds one backend's options
// struct; the daemon's YAML visitors see its fields through OptionVisitor,
// so a backend needs no YAML code (docs/DEVELOPING.md, "Backends").
//
// Threading: a registry is filled once, before any use, and only read after.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/common/camera.h"
#include "core/common/geo.h"
#include "core/common/options.h"
#include "core/common/pose.h"
#include "core/common/time.h"
#include "drivers/can/can_input.h"
#include "drivers/fusion/log_replay.h"
#include "drivers/gnss/gnss_stream.h"
#include "drivers/interface/camera_source.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

// One backend's options; copyable through Clone().
class BackendOptions {
 public:
  virtual ~BackendOptions() = default;
  virtual std::unique_ptr<BackendOptions> Clone() const = 0;
  virtual void Visit(OptionVisitor& visitor) = 0;
  virtual void Check() const = 0;  // throws OptionError
};

// The BackendOptions of a struct T with `void T::Check() const` and a
// `void VisitOptions(OptionVisitor&, T&)` found by argument-dependent lookup.
template <typename T>
class BackendOptionsOf final : public BackendOptions {
 public:
  explicit BackendOptionsOf(T value = T{}) : value_(std::move(value)) {}
  std::unique_ptr<BackendOptions> Clone() const override {
    return std::make_unique<BackendOptionsOf>(value_);
  }
  void Visit(OptionVisitor& visitor) override { VisitOptions(visitor, value_); }
  void Check() const override { value_.Check(); }
  T& value() { return value_; }
  const T& value() const { return value_; }

 private:
  T value_;
};

// The typed options inside `options`, which must hold a T.
template <typename T>
const T& OptionsAs(const BackendOptions& options) {
  return dynamic_cast<const BackendOptionsOf<T>&>(options).value();
}
template <typename T>
T& OptionsAs(BackendOptions& options) {
  return dynamic_cast<BackendOptionsOf<T>&>(options).value();
}

// Meaning of one of a backend's keys for edgecarved.yaml(5); `key` is
// relative to the backend's section, `unit` "" = from the key's suffix.
struct OptionText {
  std::string key;
  std::string unit;
  std::string text;
};

// What every registration has.
struct BackendInfo {
  std::string name;     // its value of `driver` and the name of its section
  std::string summary;  // one line: edgecarved --version and the manual page
  std::function<std::unique_ptr<BackendOptions>()> default_options;
  std::vector<OptionText> texts;  // one per key of its options
};

// A recorded drive: frames, poses and the rig's calibration together.
struct DriveSources {
  std::unique_ptr<CameraSource> camera;
  std::vector<std::unique_ptr<PoseSource>> poses;
  // The rig calibration, used when sources.vehicle_from_camera.from_source.
  std::optional<Rigid3d> vehicle_from_camera;
  GeoOrigin origin;                      // invalid when the drive has no geodetic frame
  std::string frame_convention = "enu";  // see MapInfo::frame
  PinholeIntrinsics intrinsics;
  std::string label;        // the drive's path, for the status and the map
  std::string description;  // for the log: layout, path, frames and poses
  std::uint64_t frames_total = 0;
  std::string rate;          // pacing name for the status ("realtime", "max")
  bool lossless = false;     // the queues wait instead of dropping
  bool keep_points = false;  // write the accepted front-end points at the end
};

struct DriveBackend {
  BackendInfo info;
  // Whether these options ask for this drive (e.g. a replay path is set).
  std::function<bool(const BackendOptions&)> selected;
  std::function<DriveSources(const BackendOptions&)> open;  // throws InputError
};

struct CameraBackend {
  BackendInfo info;
  // Size of the delivered images (with the configured intrinsics), pixels.
  std::function<std::pair<int, int>(const BackendOptions&)> image_size;
  std::function<std::unique_ptr<CameraSource>(const BackendOptions&)> open;
};

// A log input is replayed on the daemon clock (drivers/fusion/log_replay.h);
// first_record_time anchors the shift shared by all log inputs.
using FirstRecordTime = std::function<std::optional<TimestampNs>(const BackendOptions&)>;

struct GnssBackend {
  BackendInfo info;
  FirstRecordTime first_record_time;  // null for live inputs
  std::function<std::unique_ptr<GnssFixStream>(const BackendOptions&, LogReplayTiming)> open;
};

struct CanBackend {
  BackendInfo info;
  FirstRecordTime first_record_time;  // null for live inputs
  std::function<std::unique_ptr<CanFrameInput>(const BackendOptions&, LogReplayTiming)> open;
};

class BackendRegistry {
 public:
  void Add(DriveBackend backend) { drives_.push_back(std::move(backend)); }
  void Add(CameraBackend backend) { cameras_.push_back(std::move(backend)); }
  void Add(GnssBackend backend) { gnss_.push_back(std::move(backend)); }
  void Add(CanBackend backend) { can_.push_back(std::move(backend)); }

  const std::vector<DriveBackend>& Drives() const { return drives_; }
  const std::vector<CameraBackend>& Cameras() const { return cameras_; }
  const std::vector<GnssBackend>& Gnss() const { return gnss_; }
  const std::vector<CanBackend>& Can() const { return can_; }

  // nullptr when no backend of that kind has the name.
  const DriveBackend* FindDrive(const std::string& name) const { return Find(drives_, name); }
  const CameraBackend* FindCamera(const std::string& name) const { return Find(cameras_, name); }
  const GnssBackend* FindGnss(const std::string& name) const { return Find(gnss_, name); }
  const CanBackend* FindCan(const std::string& name) const { return Find(can_, name); }

 private:
  template <typename B>
  static const B* Find(const std::vector<B>& list, const std::string& name) {
    for (const B& b : list) {
      if (b.info.name == name) return &b;
    }
    return nullptr;
  }

  std::vector<DriveBackend> drives_;
  std::vector<CameraBackend> cameras_;
  std::vector<GnssBackend> gnss_;
  std::vector<CanBackend> can_;
};

// The backends this build was configured with (generated from
// EDGECARVE_BACKENDS, in that order). Built on first use, immutable after.
const BackendRegistry& BuiltInBackends();

// The options of every backend of one kind, by name, in registration order;
// copies deep-copy.
class BackendOptionSet {
 public:
  BackendOptionSet() = default;
  template <typename B>
  explicit BackendOptionSet(const std::vector<B>& backends) {
    for (const B& b : backends) entries_.emplace_back(b.info.name, b.info.default_options());
  }
  BackendOptionSet(const BackendOptionSet& other);
  BackendOptionSet& operator=(const BackendOptionSet& other);
  BackendOptionSet(BackendOptionSet&&) = default;
  BackendOptionSet& operator=(BackendOptionSet&&) = default;

  // nullptr for a name without options here.
  BackendOptions* Find(const std::string& name);
  const BackendOptions* Find(const std::string& name) const;
  // The typed options of a backend that must be registered.
  template <typename T>
  T& Get(const std::string& name) {
    return OptionsAs<T>(*Find(name));
  }
  template <typename T>
  const T& Get(const std::string& name) const {
    return OptionsAs<T>(*Find(name));
  }

  std::vector<std::pair<std::string, std::unique_ptr<BackendOptions>>>& Entries() {
    return entries_;
  }
  const std::vector<std::pair<std::string, std::unique_ptr<BackendOptions>>>& Entries() const {
    return entries_;
  }

 private:
  std::vector<std::pair<std::string, std::unique_ptr<BackendOptions>>> entries_;
};

}  // namespace edgecarve
