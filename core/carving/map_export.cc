#include "core/carving/map_export.h"

#include <Eigen/Geometry>

#include <charconv>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>

#include "core/common/error.h"

namespace edgecarve {

void WriteMapInputHeader(std::ostream& out) { out << "edgecarve-map-input 1\n"; }

namespace {

// Appends numbers to a line buffer: std::to_chars gives the shortest text
// that reads back to the same value, several times faster than a stream at
// max_digits10 (a live snapshot's input is tens of thousands of lines).
class Line {
 public:
  template <typename T>
  Line& operator<<(T value) {
    char number[32];  // a double's shortest form or a 64-bit integer fits
    const auto end = std::to_chars(number, number + sizeof number, value).ptr;
    text_.push_back(' ');
    text_.append(number, end);
    return *this;
  }
  // Writes the line (`tag` and the numbers) and starts the next one.
  void Write(const char* tag, std::ostream& out) {
    out << tag << text_ << '\n';
    text_.clear();
  }

 private:
  std::string text_;
};

}  // namespace

void WriteMapUpdate(const MapUpdate& update, std::ostream& out) {
  Line line;
  for (const MapCamera& c : update.cameras) {
    const Eigen::Vector3d t = c.world_from_camera.translation();
    const Eigen::Quaterniond q(c.world_from_camera.rotation());
    line << c.id << c.time_ns << t.x() << t.y() << t.z() << q.w() << q.x() << q.y() << q.z();
    line.Write("camera", out);
  }
  for (const MapPoint& p : update.points) {
    line << p.id << p.point_in_world.x() << p.point_in_world.y() << p.point_in_world.z()
         << p.mean_reprojection_error_px << p.seen_by.size();
    for (CameraId id : p.seen_by) line << id;
    line.Write("point", out);
  }
  out << "end_update\n";
}

std::vector<MapUpdate> ReadMapInput(std::istream& in, const std::string& where) {
  std::vector<MapUpdate> updates;
  MapUpdate current;
  bool open = false;
  std::string line;
  int line_no = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    const std::string at = FileLine(where, line_no);
    if (!header) {
      int version = 0;
      if (tag != "edgecarve-map-input" || !(fields >> version) || version != 1) {
        throw InputError(at, "missing 'edgecarve-map-input 1' header");
      }
      header = true;
      continue;
    }
    if (tag == "camera") {
      MapCamera c;
      double t[3];
      double q[4];
      if (!(fields >> c.id >> c.time_ns >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3])) {
        throw InputError(at, "bad camera record");
      }
      Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      if (std::abs(quat.norm() - 1.0) > 1e-6) throw InputError(at, "quaternion not unit");
      c.world_from_camera = Rigid3d::Identity();
      c.world_from_camera.linear() = quat.normalized().toRotationMatrix();
      c.world_from_camera.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
      current.cameras.push_back(c);
      open = true;
    } else if (tag == "point") {
      MapPoint p;
      std::size_t n = 0;
      if (!(fields >> p.id >> p.point_in_world.x() >> p.point_in_world.y() >>
            p.point_in_world.z() >> p.mean_reprojection_error_px >> n)) {
        throw InputError(at, "bad point record");
      }
      if (n > 100000) throw InputError(at, "too many cameras in point record");
      p.seen_by.resize(n);
      for (std::size_t k = 0; k < n; ++k) {
        if (!(fields >> p.seen_by[k])) throw InputError(at, "point record lists too few cameras");
      }
      current.points.push_back(std::move(p));
      open = true;
    } else if (tag == "end_update") {
      updates.push_back(std::move(current));
      current = MapUpdate();
      open = false;
    } else {
      throw InputError(at, "unknown record '" + tag + "'");
    }
    std::string extra;
    if (fields >> extra) throw InputError(at, "trailing text '" + extra + "'");
  }
  if (!header) throw InputError(where, "empty input");
  if (open) throw InputError(where, "last update lacks end_update");
  return updates;
}

}  // namespace edgecarve
