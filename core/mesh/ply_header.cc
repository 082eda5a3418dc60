// PLY header parsing: elements, properties and the edgecarve metadata comments.
#include <algorithm>
#include <istream>

#include "core/common/error.h"
#include "core/mesh/ply_internal.h"

namespace edgecarve::ply_internal {
namespace {

constexpr std::size_t kMaxHeaderLines = 100000;

std::optional<Type> ParseType(std::string_view name) {
  if (name == "char" || name == "int8") return Type::kInt8;
  if (name == "uchar" || name == "uint8") return Type::kUInt8;
  if (name == "short" || name == "int16") return Type::kInt16;
  if (name == "ushort" || name == "uint16") return Type::kUInt16;
  if (name == "int" || name == "int32") return Type::kInt32;
  if (name == "uint" || name == "uint32") return Type::kUInt32;
  if (name == "float" || name == "float32") return Type::kFloat32;
  if (name == "double" || name == "float64") return Type::kFloat64;
  return std::nullopt;
}

void ParseMetadataComment(std::string_view text, const std::string& where, PlyMetadata& metadata) {
  const std::string_view prefix = ply_internal::kCommentPrefix;
  if (text.substr(0, prefix.size()) == prefix) {
    const auto tokens = Tokens(text.substr(prefix.size()));
    if (!tokens.empty()) {
      const std::string_view key = tokens[0];
      auto fail = [&]() {
        throw InputError(where, "malformed metadata comment '" + std::string(text) + "'");
      };
      if (key == "origin") {
        if (tokens.size() != 4) fail();
        const auto lat = ParseNumber<double>(tokens[1]);
        const auto lon = ParseNumber<double>(tokens[2]);
        const auto alt = ParseNumber<double>(tokens[3]);
        if (!lat || !lon || !alt) fail();
        metadata.origin.latitude_deg = *lat;
        metadata.origin.longitude_deg = *lon;
        metadata.origin.altitude_m = *alt;
        metadata.origin.valid = true;
        return;
      }
      if (key == "frame") {
        if (tokens.size() != 2) fail();
        // Control bytes would make a frame the writer refuses to write back.
        for (const char c : tokens[1]) {
          if (static_cast<unsigned char>(c) < ' ' || c == 127) fail();
        }
        metadata.frame = std::string(tokens[1]);
        return;
      }
      if (key == "time_ns") {
        const auto value = tokens.size() == 2 ? ParseNumber<std::int64_t>(tokens[1]) : std::nullopt;
        if (!value) fail();
        metadata.time_ns = *value;
        return;
      }
      if (key == "sequence") {
        const auto value =
            tokens.size() == 2 ? ParseNumber<std::uint64_t>(tokens[1]) : std::nullopt;
        if (!value) fail();
        metadata.sequence = *value;
        return;
      }
    }
  }
  metadata.extra_comments.emplace_back(text);
}

}  // namespace

std::size_t TypeSize(Type type) {
  switch (type) {
    case Type::kInt8:
    case Type::kUInt8:
      return 1;
    case Type::kInt16:
    case Type::kUInt16:
      return 2;
    case Type::kInt32:
    case Type::kUInt32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) tokens.push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens;
}

Header ReadHeader(std::istream& in, const std::string& where) {
  Header header;
  header.metadata.frame.clear();
  std::string line;
  bool saw_format = false;
  for (;;) {
    if (!std::getline(in, line)) {
      throw InputError(FileLine(where, header.lines + 1), "truncated header (no end_header)");
    }
    ++header.lines;
    const std::string here = FileLine(where, header.lines);
    if (header.lines > static_cast<int>(kMaxHeaderLines)) {
      throw InputError(here, "header longer than " + std::to_string(kMaxHeaderLines) + " lines");
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (header.lines == 1) {
      if (line != "ply") throw InputError(here, "not a PLY file (first line is not 'ply')");
      continue;
    }
    const auto tokens = Tokens(line);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    if (keyword == "end_header") break;
    if (keyword == "comment") {
      const std::size_t start = line.find("comment") + 7;
      std::string_view text(line);
      text = text.substr(std::min(text.size(), start + 1));
      ParseMetadataComment(text, here, header.metadata);
    } else if (keyword == "obj_info") {
      // Free text for other tools; nothing to keep.
    } else if (keyword == "format") {
      if (tokens.size() != 3 || tokens[2] != "1.0") {
        throw InputError(here, "unsupported format line '" + line + "'");
      }
      if (tokens[1] == "ascii") {
        header.format = Format::kAscii;
      } else if (tokens[1] == "binary_little_endian") {
        header.format = Format::kBinaryLittle;
      } else if (tokens[1] == "binary_big_endian") {
        header.format = Format::kBinaryBig;
      } else {
        throw InputError(here, "unsupported format '" + std::string(tokens[1]) + "'");
      }
      saw_format = true;
    } else if (keyword == "element") {
      const auto count = tokens.size() == 3 ? ParseNumber<std::uint64_t>(tokens[2]) : std::nullopt;
      if (!count) throw InputError(here, "malformed element line '" + line + "'");
      header.elements.push_back({std::string(tokens[1]), *count, {}, header.lines});
    } else if (keyword == "property") {
      if (header.elements.empty()) throw InputError(here, "property before any element");
      Property property;
      if (tokens.size() == 5 && tokens[1] == "list") {
        property.count_type = ParseType(tokens[2]);
        const auto item = ParseType(tokens[3]);
        if (!property.count_type || !item) throw InputError(here, "unknown type in '" + line + "'");
        if (*property.count_type == Type::kFloat32 || *property.count_type == Type::kFloat64) {
          throw InputError(here, "list count type must be an integer type");
        }
        property.type = *item;
        property.name = std::string(tokens[4]);
      } else if (tokens.size() == 3) {
        const auto type = ParseType(tokens[1]);
        if (!type) throw InputError(here, "unknown type in '" + line + "'");
        property.type = *type;
        property.name = std::string(tokens[2]);
      } else {
        throw InputError(here, "malformed property line '" + line + "'");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      throw InputError(here, "unknown header keyword '" + std::string(keyword) + "'");
    }
  }
  if (!saw_format) throw InputError(where, "header has no format line");
  return header;
}

}  // namespace edgecarve::ply_internal
