// A drive recorded by edgecarved (--record DIR): the layout, its writer and
// its reader (a replay layout, detected by OpenReplayDataset).
//
// Layout (docs/RECORDING.md):
//   DIR/recording.txt   "key: values" lines, written once at the start:
//                       format, image_size, intrinsics, vehicle_from_camera
//                       (3x4), origin (absent without a geodetic frame),
//                       frame, source
//   DIR/config.yaml     the effective configuration of the recording run
//                       (with recording switched off, so it replays as is)
//   DIR/frames.txt      the index, one line per frame the core processed:
//                       "<time_ns> <sequence> <image> <world_from_vehicle 3x4>"
//   DIR/images/NNNNNNNN.png   the frame, 8-bit grey PNG (lossless)
//   DIR/can.log         the raw CAN frames in candump -l format (live runs with CAN)
//   DIR/gnss.log        the raw GNSS lines: NMEA sentences, or gpsd JSON
//
// A frame's line is appended only once its PNG is complete, in one write(),
// and cut back when that write fails, so a killed or starved recorder
// leaves a readable recording: at worst one PNG without a line (ignored)
// or, after a kill inside the write, a last line without its newline, which
// the reader skips with a message. Numbers are written with 17 significant
// digits, so the poses read back are the doubles the core used.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/common/camera.h"
#include "core/common/geo.h"
#include "core/common/image.h"
#include "core/common/pose.h"
#include "drivers/replay/replay_dataset.h"

namespace edgecarve {

inline constexpr const char* kRecordingHeaderFile = "recording.txt";
inline constexpr const char* kRecordingIndexFile = "frames.txt";
inline constexpr const char* kRecordingConfigFile = "config.yaml";
inline constexpr const char* kRecordingImageDir = "images";
inline constexpr const char* kRecordingFormat = "edgecarve-recording 1";

// The raw input logs of a recording.
enum class RawLog { kCan, kGnss };
const char* RawLogFile(RawLog log);  // "can.log", "gnss.log"

struct RecordingHeader {
  PinholeIntrinsics intrinsics;  // width and height are the recorded image size
  Rigid3d vehicle_from_camera = Rigid3d::Identity();
  GeoOrigin origin;                      // invalid: no geodetic frame
  std::string frame_convention = "enu";  // MapInfo::frame
  std::string source;                    // what delivered the frames (camera name)
};

// One line of frames.txt.
struct RecordedFrame {
  TimestampNs time_ns = 0;
  std::uint64_t sequence = 0;
  std::string image;  // relative to the recording, "images/00000012.png"
  Rigid3d world_from_vehicle = Rigid3d::Identity();
};

std::string FormatRecordingHeader(const RecordingHeader& header);
// Throws InputError (file:line) for a missing or bad key.
RecordingHeader ReadRecordingHeader(const std::filesystem::path& path);

std::string FormatRecordedFrame(const RecordedFrame& frame);  // with its newline
// Parses one line (without newline); throws InputError at `where`.
RecordedFrame ParseRecordedFrame(const std::string& line, const std::string& where);

struct RecordingIndex {
  std::vector<RecordedFrame> frames;
  // "frames.txt:N: ..." for each line skipped: malformed lines, times that
  // go back, and a truncated last line (no newline).
  std::vector<std::string> skipped;
};
// Throws InputError when the index cannot be read.
RecordingIndex ReadRecordingIndex(const std::filesystem::path& path);

bool LooksLikeRecording(const std::filesystem::path& dir);

// The recording as a replay: its frames, one pose per frame (exactly the
// world_from_vehicle the recording core looked up), its calibration and
// frame. Skipped index lines are logged as warnings. Throws InputError.
std::unique_ptr<ReplayDataset> OpenRecordingDataset(const std::filesystem::path& dir);

// Where a recorder puts its frames; the daemon's recorder thread owns one.
class FrameRecordSink {
 public:
  virtual ~FrameRecordSink() = default;
  // Stores one frame and its pose; "" on success, else why it was not
  // stored (the recording is then as before the call). *bytes: bytes
  // added to the recording.
  virtual std::string Append(const Frame& frame, const Rigid3d& world_from_vehicle,
                             std::uint64_t* bytes) = 0;
  // Appends whole lines (each with its newline) to a raw log; "" or why
  // not (the log is then as before the call). *bytes: bytes added.
  virtual std::string AppendLines(RawLog log, const std::string& lines, std::uint64_t* bytes) = 0;
  // Free bytes where the recording goes; nullopt when unknown.
  virtual std::optional<std::uint64_t> FreeBytes() const = 0;
  // The world anchor learnt after the recording started (live sources
  // anchored at their first fix, before any frame): "" or why it was not
  // stored (the header is then as before).
  virtual std::string SetOrigin(const GeoOrigin& origin) = 0;
};

// Writes the layout above with POSIX calls (errno reported per call).
// Threading: one thread makes every call.
class RecordingWriter final : public FrameRecordSink {
 public:
  // Creates `dir` (it must not hold a recording), images/, recording.txt and
  // config.yaml, and opens frames.txt. Throws InputError naming the path
  // and errno.
  // `png_compression`: zlib level 0..9 (1: fast, 9: smallest).
  RecordingWriter(const std::filesystem::path& dir, const RecordingHeader& header,
                  const std::string& config_yaml, int png_compression = 1);
  ~RecordingWriter() override;
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  std::string Append(const Frame& frame, const Rigid3d& world_from_vehicle,
                     std::uint64_t* bytes) override;
  std::string AppendLines(RawLog log, const std::string& lines, std::uint64_t* bytes) override;
  std::optional<std::uint64_t> FreeBytes() const override;  // statvfs of the folder
  // Replaces recording.txt by one with the origin (a new file renamed over
  // it, so a crash leaves one or the other).
  std::string SetOrigin(const GeoOrigin& origin) override;

  const std::filesystem::path& Dir() const { return dir_; }
  std::uint64_t BytesAtStart() const { return bytes_at_start_; }  // header + configuration

 private:
  std::filesystem::path dir_;
  RecordingHeader header_;
  int png_compression_ = 1;
  int index_fd_ = -1;
  std::uint64_t index_size_ = 0;  // bytes of complete lines in frames.txt
  std::uint64_t next_image_ = 0;
  std::uint64_t bytes_at_start_ = 0;
  struct LogFile {
    int fd = -1;  // opened at the first line
    std::uint64_t size = 0;
  };
  LogFile logs_[2];  // by RawLog
};

// `dir` when it holds no recording yet, else the first of dir-2, dir-3, ...
// that does not exist (a restarted daemon never mixes two runs).
std::filesystem::path FreshRecordingDir(const std::filesystem::path& dir);

}  // namespace edgecarve
