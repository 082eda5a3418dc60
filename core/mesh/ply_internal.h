// Pieces shared by the PLY writer and reader; not part of the public API.
#pragma once

#include <charconv>
#include <cstdint>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/mesh/ply.h"

namespace edgecarve::ply_internal {

inline constexpr const char* kCommentPrefix = "edgecarve ";

// Header comment lines ("comment ...\n") for the metadata.
std::string MetadataHeader(const PlyMetadata& metadata);

// Shortest text that reads back to exactly `value`.
std::string ExactDouble(double value);

// Header model and parsing, shared by the PLY reader's parts.
enum class Format { kAscii, kBinaryLittle, kBinaryBig };
enum class Type { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

std::size_t TypeSize(Type type);

struct Property {
  std::string name;
  Type type = Type::kFloat32;      // item type for lists
  std::optional<Type> count_type;  // set for list properties
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  int header_line = 0;
};

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  PlyMetadata metadata;
  int lines = 0;  // header lines consumed, including end_header
};

// Whitespace-separated tokens (a trailing '\r' counts as whitespace).
std::vector<std::string_view> Tokens(std::string_view line);

template <typename T>
std::optional<T> ParseNumber(std::string_view text) {
  T value{};
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

// Reads up to and including end_header. Throws InputError("where:line", ...).
Header ReadHeader(std::istream& in, const std::string& where);

}  // namespace edgecarve::ply_internal
