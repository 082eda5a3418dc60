#include "drivers/replay/recording.h"

#include <fcntl.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/common/error.h"
#include "core/common/log.h"
#include "drivers/replay/key_value_file.h"
#include "drivers/replay/kitti_odometry.h"

namespace edgecarve {

namespace fs = std::filesystem;

namespace {

// 17 significant digits: strtod gives back the same double.
void AppendNumber(std::string* out, double value) {
  char text[32];
  std::snprintf(text, sizeof text, " %.17g", value);
  *out += text;
}

void AppendRigid(std::string* out, const Rigid3d& t) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) AppendNumber(out, t.linear()(r, c));
    AppendNumber(out, t.translation()(r));
  }
}

Rigid3d RigidFrom3x4(const Eigen::Matrix<double, 3, 4>& m) {
  Rigid3d t = Rigid3d::Identity();
  t.linear() = m.leftCols<3>();
  t.translation() = m.col(3);
  return t;
}

// Writes all of `data` to a new file; "" or the reason (the file removed).
std::string WriteNewFile(const fs::path& path, const void* data, std::size_t size) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return path.string() + ": open: " + ErrnoText(errno);
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::size_t done = 0;
  std::string error;
  while (done < size) {
    const ssize_t n = write(fd, p + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = path.string() + ": write: " + ErrnoText(n < 0 ? errno : ENOSPC);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (close(fd) != 0 && error.empty()) error = path.string() + ": close: " + ErrnoText(errno);
  if (!error.empty()) unlink(path.c_str());
  return error;
}

class RecordingDataset final : public ReplayDataset {
 public:
  RecordingDataset(fs::path dir, RecordingHeader header, RecordingIndex index)
      : dir_(std::move(dir)), header_(std::move(header)), index_(std::move(index)) {
    for (const RecordedFrame& f : index_.frames) {
      PoseSample sample;
      sample.time_ns = f.time_ns;
      sample.world_from_vehicle = f.world_from_vehicle;
      poses_.push_back(sample);
    }
  }
  ReplayLayout Layout() const override { return ReplayLayout::kRecording; }
  fs::path Path() const override { return dir_; }
  std::size_t NumFrames() const override { return index_.frames.size(); }
  TimestampNs FrameTime(std::size_t i) const override { return index_.frames[i].time_ns; }
  std::uint64_t FrameSequence(std::size_t i) const override { return index_.frames[i].sequence; }
  GrayImage LoadImage(std::size_t i) const override {
    return LoadGrayImage(dir_ / index_.frames[i].image, header_.intrinsics.width,
                         header_.intrinsics.height);
  }
  const PinholeIntrinsics& Intrinsics() const override { return header_.intrinsics; }
  const std::vector<PoseSample>& VehiclePoses() const override { return poses_; }
  Rigid3d VehicleFromCamera() const override { return header_.vehicle_from_camera; }
  GeoOrigin Origin() const override { return header_.origin; }
  std::string FrameConvention() const override { return header_.frame_convention; }

 private:
  fs::path dir_;
  RecordingHeader header_;
  RecordingIndex index_;
  std::vector<PoseSample> poses_;
};

}  // namespace

const char* RawLogFile(RawLog log) { return log == RawLog::kCan ? "can.log" : "gnss.log"; }

std::string FormatRecordingHeader(const RecordingHeader& h) {
  std::string out = std::string("format: ") + kRecordingFormat + "\n";
  out += "image_size: " + std::to_string(h.intrinsics.width) + " " +
         std::to_string(h.intrinsics.height) + "\n";
  out += "intrinsics:";
  for (double v : {h.intrinsics.fx, h.intrinsics.fy, h.intrinsics.cx, h.intrinsics.cy}) {
    AppendNumber(&out, v);
  }
  out += "\nvehicle_from_camera:";
  AppendRigid(&out, h.vehicle_from_camera);
  out += "\n";
  if (h.origin.valid) {
    out += "origin:";
    for (double v : {h.origin.latitude_deg, h.origin.longitude_deg, h.origin.altitude_m}) {
      AppendNumber(&out, v);
    }
    out += "\n";
  }
  out += "frame: " + h.frame_convention + "\n";
  out += "source: " + h.source + "\n";
  return out;
}

RecordingHeader ReadRecordingHeader(const fs::path& path) {
  const KeyValueFile file = KeyValueFile::Read(path);
  if (file.Text("format") != kRecordingFormat) {
    throw InputError(path.string(), "format is '" + file.Text("format") + "', expected '" +
                                        kRecordingFormat + "'");
  }
  RecordingHeader h;
  const auto size = file.Numbers("image_size", 2);
  const auto k = file.Numbers("intrinsics", 4);
  h.intrinsics.width = static_cast<int>(size[0]);
  h.intrinsics.height = static_cast<int>(size[1]);
  h.intrinsics.fx = k[0];
  h.intrinsics.fy = k[1];
  h.intrinsics.cx = k[2];
  h.intrinsics.cy = k[3];
  try {
    h.intrinsics.Check();
  } catch (const InputError& e) {
    throw InputError(path.string(), std::string("intrinsics: ") + e.what());
  }
  h.vehicle_from_camera = RigidFrom3x4(file.Matrix3x4("vehicle_from_camera"));
  if (!IsValidRigid(h.vehicle_from_camera)) {
    throw InputError(path.string(), "vehicle_from_camera is not a rigid transform");
  }
  if (file.Has("origin")) {
    const Eigen::Vector3d o = file.Vector3("origin");
    h.origin = GeoOrigin{o[0], o[1], o[2], true};
  }
  h.frame_convention = file.Text("frame");
  if (h.frame_convention.empty()) throw InputError(path.string(), "'frame' is missing or empty");
  h.source = file.Has("source") ? file.Text("source") : "";
  return h;
}

std::string FormatRecordedFrame(const RecordedFrame& f) {
  std::string out = std::to_string(f.time_ns) + " " + std::to_string(f.sequence) + " " + f.image;
  AppendRigid(&out, f.world_from_vehicle);
  out += "\n";
  return out;
}

RecordedFrame ParseRecordedFrame(const std::string& line, const std::string& where) {
  std::istringstream tokens(line);
  std::string time, sequence, image, rest;
  if (!(tokens >> time >> sequence >> image)) {
    throw InputError(where, "expected '<time_ns> <sequence> <image> <12 pose numbers>'");
  }
  RecordedFrame f;
  auto integer = [&](const std::string& token, auto* value, const char* what) {
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
    if (ec != std::errc() || end != token.data() + token.size()) {
      throw InputError(where, std::string("bad ") + what + " '" + token + "'");
    }
  };
  integer(time, &f.time_ns, "time_ns");
  integer(sequence, &f.sequence, "sequence");
  if (image.find("..") != std::string::npos || image.front() == '/') {
    throw InputError(where, "image path '" + image + "' leaves the recording");
  }
  f.image = image;
  std::getline(tokens, rest);
  std::vector<double> n;
  std::string bad;
  if (!ParseNumberList(rest, /*finite_only=*/true, &n, &bad)) {
    throw InputError(where, "bad pose number '" + bad + "'");
  }
  if (n.size() != 12) {
    throw InputError(where, "pose has " + std::to_string(n.size()) + " numbers, expected 12");
  }
  Eigen::Matrix<double, 3, 4> m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = n[static_cast<std::size_t>(r * 4 + c)];
  }
  f.world_from_vehicle = RigidFrom3x4(m);
  if (!IsValidRigid(f.world_from_vehicle)) {
    throw InputError(where, "world_from_vehicle is not a rigid transform");
  }
  return f;
}

RecordingIndex ReadRecordingIndex(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  std::stringstream whole;
  whole << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), "read error: " + ErrnoText(errno));
  const std::string text = whole.str();
  RecordingIndex index;
  std::size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    ++line_number;
    const std::size_t end = text.find('\n', start);
    const std::string where = FileLine(path.string(), line_number);
    if (end == std::string::npos) {
      index.skipped.push_back(where +
                              ": truncated last line (no newline: the recording was interrupted "
                              "while writing it), skipped");
      break;
    }
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    try {
      RecordedFrame f = ParseRecordedFrame(line, where);
      // Equal times are kept: a camera may stamp two frames alike, and the
      // core processed both (each gets the pose of that time).
      if (!index.frames.empty() && f.time_ns < index.frames.back().time_ns) {
        throw InputError(where, "time " + std::to_string(f.time_ns) +
                                    " is before the previous frame's " +
                                    std::to_string(index.frames.back().time_ns));
      }
      index.frames.push_back(std::move(f));
    } catch (const InputError& e) {
      index.skipped.push_back(std::string(e.what()) + ", skipped");
    }
  }
  return index;
}

bool LooksLikeRecording(const fs::path& dir) {
  return fs::is_regular_file(dir / kRecordingHeaderFile);
}

std::unique_ptr<ReplayDataset> OpenRecordingDataset(const fs::path& dir) {
  RecordingHeader header = ReadRecordingHeader(dir / kRecordingHeaderFile);
  RecordingIndex index = ReadRecordingIndex(dir / kRecordingIndexFile);
  for (const std::string& skipped : index.skipped) EC_LOG(kWarning, "replay") << skipped;
  return std::make_unique<RecordingDataset>(dir, std::move(header), std::move(index));
}

fs::path FreshRecordingDir(const fs::path& dir) {
  if (!LooksLikeRecording(dir)) return dir;
  for (int n = 2;; ++n) {
    fs::path candidate = dir;
    candidate += "-" + std::to_string(n);
    if (!fs::exists(candidate)) return candidate;
  }
}

RecordingWriter::RecordingWriter(const fs::path& dir, const RecordingHeader& header,
                                 const std::string& config_yaml, int png_compression)
    : dir_(dir), header_(header), png_compression_(png_compression) {
  if (LooksLikeRecording(dir_)) throw InputError(dir_.string(), "already holds a recording");
  std::error_code error;
  fs::create_directories(dir_ / kRecordingImageDir, error);
  if (error) throw InputError((dir_ / kRecordingImageDir).string(), error.message());
  const std::string text = FormatRecordingHeader(header);
  // The configuration first: recording.txt marks a recording as complete
  // enough to replay.
  for (const auto& [name, content] :
       {std::pair{kRecordingConfigFile, config_yaml}, std::pair{kRecordingHeaderFile, text}}) {
    const std::string failed = WriteNewFile(dir_ / name, content.data(), content.size());
    if (!failed.empty()) throw InputError("recording", failed);
    bytes_at_start_ += content.size();
  }
  const fs::path index = dir_ / kRecordingIndexFile;
  index_fd_ = open(index.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (index_fd_ < 0) throw InputError(index.string(), "open: " + ErrnoText(errno));
}

RecordingWriter::~RecordingWriter() {
  if (index_fd_ >= 0) close(index_fd_);
  for (const LogFile& log : logs_) {
    if (log.fd >= 0) close(log.fd);
  }
}

std::string RecordingWriter::SetOrigin(const GeoOrigin& origin) {
  RecordingHeader header = header_;
  header.origin = origin;
  const std::string text = FormatRecordingHeader(header);
  const fs::path path = dir_ / kRecordingHeaderFile;
  const fs::path fresh = path.string() + ".new";
  unlink(fresh.c_str());  // left by a crash between write and rename
  if (std::string failed = WriteNewFile(fresh, text.data(), text.size()); !failed.empty()) {
    return failed;
  }
  if (rename(fresh.c_str(), path.c_str()) != 0) {
    const std::string error = path.string() + ": rename: " + ErrnoText(errno);
    unlink(fresh.c_str());
    return error;
  }
  header_ = header;
  return {};
}

std::optional<std::uint64_t> RecordingWriter::FreeBytes() const {
  struct statvfs fs_stats {};
  if (statvfs(dir_.c_str(), &fs_stats) != 0) return std::nullopt;
  return static_cast<std::uint64_t>(fs_stats.f_bavail) * fs_stats.f_frsize;
}

std::string RecordingWriter::AppendLines(RawLog which, const std::string& lines,
                                         std::uint64_t* bytes) {
  *bytes = 0;
  LogFile& log = logs_[static_cast<int>(which)];
  const fs::path path = dir_ / RawLogFile(which);
  if (log.fd < 0) {
    log.fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
    if (log.fd < 0) return path.string() + ": open: " + ErrnoText(errno);
  }
  std::size_t done = 0;
  while (done < lines.size()) {
    const ssize_t n = write(log.fd, lines.data() + done, lines.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int why = n < 0 ? errno : ENOSPC;
      // Whole lines only: the log is cut back to where this batch began.
      if (ftruncate(log.fd, static_cast<off_t>(log.size)) != 0) {
        EC_LOG(kError, "record") << path.string()
                                 << ": cannot cut back a partial batch: " << ErrnoText(errno);
      }
      return path.string() + ": write: " + ErrnoText(why);
    }
    done += static_cast<std::size_t>(n);
  }
  log.size += lines.size();
  *bytes = lines.size();
  return {};
}

std::string RecordingWriter::Append(const Frame& frame, const Rigid3d& world_from_vehicle,
                                    std::uint64_t* bytes) {
  *bytes = 0;
  const GrayImage& image = frame.image;
  const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data()));
  std::vector<std::uint8_t> png;
  try {
    if (!cv::imencode(".png", mat, png, {cv::IMWRITE_PNG_COMPRESSION, png_compression_})) {
      return "PNG encoding failed";
    }
  } catch (const cv::Exception& e) {
    return std::string("PNG encoding failed: ") + e.what();
  }
  char name[32];
  std::snprintf(name, sizeof name, "%s/%08" PRIu64 ".png", kRecordingImageDir, next_image_);
  const fs::path image_path = dir_ / name;
  if (std::string failed = WriteNewFile(image_path, png.data(), png.size()); !failed.empty()) {
    return failed;
  }
  RecordedFrame record;
  record.time_ns = frame.time_ns;
  record.sequence = frame.sequence;
  record.image = name;
  record.world_from_vehicle = world_from_vehicle;
  const std::string line = FormatRecordedFrame(record);
  // One write, so that a kill leaves the line whole or cut (no newline);
  // a failed or short write is cut back to the last whole line.
  ssize_t n = 0;
  do {
    n = write(index_fd_, line.data(), line.size());
  } while (n < 0 && errno == EINTR);
  if (n != static_cast<ssize_t>(line.size())) {
    const int why = n < 0 ? errno : ENOSPC;
    if (ftruncate(index_fd_, static_cast<off_t>(index_size_)) != 0) {
      EC_LOG(kError, "record") << dir_.string() << "/" << kRecordingIndexFile
                               << ": cannot cut back a partial line: " << ErrnoText(errno);
    }
    unlink(image_path.c_str());
    return (dir_ / kRecordingIndexFile).string() + ": write: " + ErrnoText(why);
  }
  index_size_ += line.size();
  ++next_image_;
  *bytes = png.size() + line.size();
  return {};
}

}  // namespace edgecarve
