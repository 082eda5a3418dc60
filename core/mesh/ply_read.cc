// PLY reader: binary (either byte order) and ASCII, generic over element and
// property layouts. Every count read from the file is checked against the
// bytes that remain before anything is allocated for it.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <istream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>

#include "core/common/error.h"
#include "core/mesh/ply.h"
#include "core/mesh/ply_internal.h"

namespace edgecarve {
namespace {

using ply_internal::Element;
using ply_internal::Format;
using ply_internal::Header;
using ply_internal::ParseNumber;
using ply_internal::Property;
using ply_internal::ReadHeader;
using ply_internal::Tokens;
using ply_internal::Type;
using ply_internal::TypeSize;

// Sequential values of the body, binary or ASCII, with the position for
// messages. Values come back as double: exact for every PLY type.
class BodyReader {
 public:
  BodyReader(std::string data, Format format, std::string where, int header_lines)
      : data_(std::move(data)), format_(format), where_(std::move(where)), line_(header_lines) {}

  std::size_t Remaining() const { return data_.size() - pos_; }
  bool binary() const { return format_ != Format::kAscii; }

  // Starts an element instance; ASCII rows are one per line.
  void BeginRow() {
    if (binary()) return;
    for (;;) {
      if (pos_ >= data_.size()) {
        ++line_;
        Fail("file ends before all elements were read");
      }
      const std::size_t end = std::min(data_.find('\n', pos_), data_.size());
      ++line_;
      row_tokens_ = Tokens(std::string_view(data_).substr(pos_, end - pos_));
      row_index_ = 0;
      pos_ = std::min(end + 1, data_.size());
      if (!row_tokens_.empty()) return;
    }
  }
  void EndRow() {
    if (!binary() && row_index_ != row_tokens_.size()) Fail("extra values on the line");
  }

  double Read(Type type) {
    if (!binary()) {
      if (row_index_ >= row_tokens_.size()) Fail("too few values on the line");
      const auto value = ParseNumber<double>(row_tokens_[row_index_++]);
      if (!value) Fail("malformed number '" + std::string(row_tokens_[row_index_ - 1]) + "'");
      return *value;
    }
    const std::size_t size = TypeSize(type);
    if (Remaining() < size) Fail("file truncated (data ends early)");
    unsigned char raw[8];
    std::memcpy(raw, data_.data() + pos_, size);
    pos_ += size;
    const bool swap = (format_ == Format::kBinaryBig) != (std::endian::native == std::endian::big);
    if (swap) std::reverse(raw, raw + size);
    return Decode(type, raw);
  }

  // A list length, checked against what remains so that a corrupt count
  // cannot make the caller allocate or loop for gigabytes.
  std::uint64_t ReadCount(Type count_type, Type item_type) {
    const double value = Read(count_type);
    if (value < 0 || value != std::floor(value)) Fail("list length is not a non-negative integer");
    const auto count = static_cast<std::uint64_t>(value);
    const std::size_t available =
        binary() ? Remaining() / TypeSize(item_type) : row_tokens_.size() - row_index_;
    if (count > available) {
      Fail("list of " + std::to_string(count) + " values exceeds the remaining data");
    }
    return count;
  }

  // Rows that can still be present, for checking declared counts up front.
  std::uint64_t MaxRows(std::size_t min_row_bytes) const {
    // An ASCII row takes at least two bytes (a digit and a newline).
    return Remaining() / std::max<std::size_t>(binary() ? min_row_bytes : 2, 1);
  }

  [[noreturn]] void Fail(const std::string& what) const {
    if (binary())
      throw InputError(where_, what + " (at byte " + std::to_string(pos_) + " of the data)");
    throw InputError(FileLine(where_, line_), what);
  }

 private:
  static double Decode(Type type, const unsigned char* raw) {
    switch (type) {
      case Type::kInt8:
        return static_cast<std::int8_t>(raw[0]);
      case Type::kUInt8:
        return raw[0];
      case Type::kInt16:
        return Load<std::int16_t>(raw);
      case Type::kUInt16:
        return Load<std::uint16_t>(raw);
      case Type::kInt32:
        return Load<std::int32_t>(raw);
      case Type::kUInt32:
        return Load<std::uint32_t>(raw);
      case Type::kFloat32:
        return Load<float>(raw);
      case Type::kFloat64:
        return Load<double>(raw);
    }
    return 0.0;
  }
  template <typename T>
  static double Load(const unsigned char* raw) {
    T value;
    std::memcpy(&value, raw, sizeof(T));
    return static_cast<double>(value);
  }

  std::string data_;
  Format format_;
  std::string where_;
  int line_;
  std::size_t pos_ = 0;
  std::vector<std::string_view> row_tokens_;
  std::size_t row_index_ = 0;
};

struct ParsedPly {
  PlyPointCloud cloud;  // positions, plus attributes when requested
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

void SkipProperty(BodyReader& body, const Property& property) {
  if (!property.count_type) {
    body.Read(property.type);
    return;
  }
  const std::uint64_t n = body.ReadCount(*property.count_type, property.type);
  for (std::uint64_t k = 0; k < n; ++k) body.Read(property.type);
}

void ReadVertices(BodyReader& body, const Element& element, const std::string& where,
                  bool keep_attributes, PlyPointCloud& cloud) {
  int axis_of[3] = {-1, -1, -1};
  int color_of[3] = {-1, -1, -1};
  std::vector<int> scalar_slot(element.properties.size(), -1);
  std::size_t min_row_bytes = 0;
  const char* axes[3] = {"x", "y", "z"};
  const char* channels[3] = {"red", "green", "blue"};
  for (std::size_t p = 0; p < element.properties.size(); ++p) {
    const Property& property = element.properties[p];
    min_row_bytes += TypeSize(property.count_type.value_or(property.type));
    for (int a = 0; a < 3; ++a) {
      if (property.name == axes[a] && !property.count_type) axis_of[a] = static_cast<int>(p);
      if (property.name == channels[a] && !property.count_type) color_of[a] = static_cast<int>(p);
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (axis_of[a] < 0 && element.count > 0) {
      throw InputError(FileLine(where, element.header_line),
                       std::string("vertex element has no scalar property ") + axes[a]);
    }
  }
  const bool has_colors =
      keep_attributes && color_of[0] >= 0 && color_of[1] >= 0 && color_of[2] >= 0;
  if (element.count > body.MaxRows(min_row_bytes)) {
    body.Fail("declares " + std::to_string(element.count) +
              " vertices, more than the remaining data can hold");
  }
  if (keep_attributes) {
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      const bool is_axis = std::count(axis_of, axis_of + 3, static_cast<int>(p)) > 0;
      const bool is_color =
          has_colors && std::count(color_of, color_of + 3, static_cast<int>(p)) > 0;
      if (property.count_type || is_axis || is_color) continue;
      scalar_slot[p] = static_cast<int>(cloud.scalars.size());
      cloud.scalars.emplace_back(property.name, std::vector<float>());
      cloud.scalars.back().second.reserve(element.count);
    }
  }
  cloud.points.reserve(element.count);
  if (has_colors) cloud.colors.reserve(element.count);
  for (std::uint64_t i = 0; i < element.count; ++i) {
    body.BeginRow();
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    std::array<std::uint8_t, 3> color{};
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (property.count_type) {
        SkipProperty(body, property);
        continue;
      }
      const double value = body.Read(property.type);
      for (int a = 0; a < 3; ++a) {
        if (axis_of[a] == static_cast<int>(p)) point[a] = value;
        if (has_colors && color_of[a] == static_cast<int>(p)) {
          color[a] = static_cast<std::uint8_t>(std::clamp(value, 0.0, 255.0));
        }
      }
      if (scalar_slot[p] >= 0) {
        cloud.scalars[scalar_slot[p]].second.push_back(static_cast<float>(value));
      }
    }
    body.EndRow();
    if (!point.allFinite()) body.Fail("vertex " + std::to_string(i) + " is not finite");
    cloud.points.push_back(point);
    if (has_colors) cloud.colors.push_back(color);
  }
}

void ReadFaces(BodyReader& body, const Element& element,
               std::vector<std::array<std::uint32_t, 3>>& triangles) {
  int list_of = -1;
  std::size_t min_row_bytes = 0;
  for (std::size_t p = 0; p < element.properties.size(); ++p) {
    const Property& property = element.properties[p];
    min_row_bytes += TypeSize(property.count_type.value_or(property.type));
    if (property.count_type &&
        (property.name == "vertex_indices" || property.name == "vertex_index")) {
      list_of = static_cast<int>(p);
    }
  }
  if (list_of < 0 && element.count > 0) {
    body.Fail("face element has no vertex_indices list");
  }
  if (element.count > body.MaxRows(min_row_bytes)) {
    body.Fail("declares " + std::to_string(element.count) +
              " faces, more than the remaining data can hold");
  }
  triangles.reserve(triangles.size() + element.count);
  std::vector<std::uint32_t> polygon;
  for (std::uint64_t i = 0; i < element.count; ++i) {
    body.BeginRow();
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (static_cast<int>(p) != list_of) {
        SkipProperty(body, property);
        continue;
      }
      const std::uint64_t n = body.ReadCount(*property.count_type, property.type);
      if (n < 3) body.Fail("face " + std::to_string(i) + " has fewer than 3 vertices");
      polygon.clear();
      for (std::uint64_t k = 0; k < n; ++k) {
        const double index = body.Read(property.type);
        if (index < 0 || index != std::floor(index) ||
            index > static_cast<double>(std::numeric_limits<std::uint32_t>::max())) {
          body.Fail("face " + std::to_string(i) + " has invalid vertex index " +
                    ply_internal::ExactDouble(index));
        }
        polygon.push_back(static_cast<std::uint32_t>(index));
      }
      // Polygons become a fan around their first corner.
      for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
      }
    }
    body.EndRow();
  }
}

ParsedPly Parse(std::istream& in, const std::string& where, PlyMetadata* metadata,
                bool keep_attributes) {
  Header header = ReadHeader(in, where);
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(where, "read failed");
  BodyReader body(std::move(data), header.format, where, header.lines);

  ParsedPly parsed;
  bool saw_vertices = false;
  for (const Element& element : header.elements) {
    if (element.name == "vertex") {
      if (saw_vertices)
        throw InputError(FileLine(where, element.header_line), "second vertex element");
      saw_vertices = true;
      ReadVertices(body, element, where, keep_attributes, parsed.cloud);
    } else if (element.name == "face") {
      if (keep_attributes) {
        // Faces are not wanted: skip them, still checking the data.
        for (std::uint64_t i = 0; i < element.count; ++i) {
          body.BeginRow();
          for (const Property& property : element.properties) SkipProperty(body, property);
          body.EndRow();
        }
      } else {
        ReadFaces(body, element, parsed.triangles);
      }
    } else {
      std::size_t min_row_bytes = 0;
      for (const Property& property : element.properties) {
        min_row_bytes += TypeSize(property.count_type.value_or(property.type));
      }
      if (element.count > body.MaxRows(min_row_bytes)) {
        body.Fail("element '" + element.name + "' declares more rows than the data holds");
      }
      for (std::uint64_t i = 0; i < element.count; ++i) {
        body.BeginRow();
        for (const Property& property : element.properties) SkipProperty(body, property);
        body.EndRow();
      }
    }
  }
  const std::size_t vertex_count = parsed.cloud.points.size();
  for (std::size_t t = 0; t < parsed.triangles.size(); ++t) {
    for (const std::uint32_t index : parsed.triangles[t]) {
      if (index >= vertex_count) {
        throw InputError(where, "triangle " + std::to_string(t) + " references vertex " +
                                    std::to_string(index) + " of " + std::to_string(vertex_count));
      }
    }
  }
  if (metadata != nullptr) *metadata = std::move(header.metadata);
  return parsed;
}

std::ifstream OpenBinary(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  return in;
}

}  // namespace

TriangleMesh ReadPly(std::istream& in, const std::string& where, PlyMetadata* metadata) {
  ParsedPly parsed = Parse(in, where, metadata, false);
  TriangleMesh mesh;
  mesh.vertices = std::move(parsed.cloud.points);
  mesh.triangles = std::move(parsed.triangles);
  return mesh;
}

TriangleMesh ReadPlyFile(const std::filesystem::path& path, PlyMetadata* metadata) {
  std::ifstream in = OpenBinary(path);
  return ReadPly(in, path.string(), metadata);
}

PlyPointCloud ReadPlyPointCloud(std::istream& in, const std::string& where, PlyMetadata* metadata) {
  return Parse(in, where, metadata, true).cloud;
}

PlyPointCloud ReadPlyPointCloudFile(const std::filesystem::path& path, PlyMetadata* metadata) {
  std::ifstream in = OpenBinary(path);
  return ReadPlyPointCloud(in, path.string(), metadata);
}

}  // namespace edgecarve
