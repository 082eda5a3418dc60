#include "daemon/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/common/error.h"
#include "core/common/options.h"
#include "daemon/config_schema.h"

namespace edgecarve {
namespace {

struct ParseContext {
  std::string source;
  std::vector<std::string> errors;
  // Where each key of the file is, by dotted path, to place the error of a
  // failed Check() (OptionError::field) without parsing again.
  std::map<std::string, YAML::Mark> marks;

  void Error(const YAML::Mark& mark, const std::string& key_path, const std::string& reason) {
    std::string where = source;
    if (mark.line >= 0) {
      where += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
    }
    errors.push_back(where + ": " + (key_path.empty() ? "" : key_path + ": ") + reason);
  }
};

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Offset of the first byte that breaks strict UTF-8 (no overlong forms,
// surrogates or values above U+10FFFF), or npos when `s` is valid. String
// values must be UTF-8: the YAML emitter cannot write other bytes back, so
// the effective configuration would not parse to the same options.
std::size_t InvalidUtf8Offset(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      n = 1;
      cp = c & 0x1Fu;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 2;
      cp = c & 0x0Fu;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3;
      cp = c & 0x07u;
    } else {
      return i;
    }
    if (i + n >= s.size()) return i;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0u) != 0x80u) return i;
      cp = (cp << 6) | (d & 0x3Fu);
    }
    if ((n == 2 && cp < 0x800) || (n == 3 && (cp < 0x10000 || cp > 0x10FFFF)) ||
        (cp >= 0xD800 && cp <= 0xDFFF)) {
      return i;
    }
    i += n + 1;
  }
  return std::string_view::npos;
}

const char* TypeName(bool*) { return "a boolean (true/false)"; }
const char* TypeName(int*) { return "an integer"; }
const char* TypeName(std::int64_t*) { return "an integer"; }
const char* TypeName(std::uint64_t*) { return "a non-negative integer"; }
const char* TypeName(double*) { return "a number"; }

template <typename S>
void ParseSection(const YAML::Node& node, const std::string& prefix, S& options,
                  ParseContext& context);

// Fills one options struct from a YAML mapping.
class ParseVisitor {
 public:
  ParseVisitor(const YAML::Node& map, std::string prefix, ParseContext& context)
      : prefix_(std::move(prefix)), context_(context) {
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (!it->first.IsScalar()) {
        context_.Error(it->first.Mark(), prefix_, "keys must be plain names");
        continue;
      }
      if (entries_.count(key) != 0) {
        context_.Error(it->first.Mark(), prefix_ + key, "duplicate key");
        continue;
      }
      entries_.emplace(key, Entry{it->first, it->second});
      order_.push_back(key);
    }
  }

  template <typename T>
  void Field(const char* key, T& value) {
    const YAML::Node* node = Find(key);
    if (node == nullptr) return;
    if (!node->IsScalar()) {
      context_.Error(node->Mark(), prefix_ + key, std::string("expected ") + TypeName(&value));
      return;
    }
    try {
      if (std::is_unsigned_v<T> && !std::is_same_v<T, bool> && !node->Scalar().empty() &&
          node->Scalar()[0] == '-') {
        throw YAML::Exception(node->Mark(), "negative");
      }
      value = node->as<T>();
    } catch (const YAML::Exception&) {
      context_.Error(
          node->Mark(), prefix_ + key,
          std::string("expected ") + TypeName(&value) + ", got '" + node->Scalar() + "'");
    }
  }

  void Field(const char* key, std::string& value) {
    const YAML::Node* node = Find(key);
    if (node == nullptr) return;
    if (node->IsNull()) {
      value.clear();
    } else if (node->IsScalar()) {
      // The offending bytes are not echoed: the message must stay printable.
      if (const std::size_t bad = InvalidUtf8Offset(node->Scalar()); bad != std::string::npos) {
        char byte[8];
        std::snprintf(byte, sizeof byte, "0x%02x",
                      static_cast<unsigned>(static_cast<unsigned char>(node->Scalar()[bad])));
        context_.Error(node->Mark(), prefix_ + key,
                       "the string is not valid UTF-8 (byte " + std::string(byte) + " at offset " +
                           std::to_string(bad) + " of the value)");
        return;
      }
      value = node->Scalar();
    } else {
      context_.Error(node->Mark(), prefix_ + key, "expected a string");
    }
  }

  void Field(const char* key, std::vector<double>& value) {
    const YAML::Node* node = Find(key);
    if (node == nullptr) return;
    if (!node->IsSequence()) {
      context_.Error(node->Mark(), prefix_ + key, "expected a list of numbers, e.g. [0, 0, 0]");
      return;
    }
    std::vector<double> parsed;
    for (const auto& item : *node) {
      try {
        if (!item.IsScalar()) throw YAML::Exception(item.Mark(), "not a scalar");
        parsed.push_back(item.as<double>());
      } catch (const YAML::Exception&) {
        context_.Error(item.Mark(), prefix_ + key, "expected a number in the list");
        return;
      }
    }
    value = std::move(parsed);
  }

  void Field(const char* key, Eigen::Vector3d& value) {
    std::vector<double> list{value.x(), value.y(), value.z()};
    const std::size_t errors_before = context_.errors.size();
    Field(key, list);
    if (context_.errors.size() != errors_before) return;
    if (list.size() != 3) {
      const YAML::Node* node = Find(key);
      context_.Error(node->Mark(), prefix_ + key, "expected 3 numbers [x, y, z]");
      return;
    }
    value = Eigen::Vector3d(list[0], list[1], list[2]);
  }

  template <typename E>
  void Enum(const char* key, E& value, const EnumNames<E>& names) {
    const YAML::Node* node = Find(key);
    if (node == nullptr) return;
    std::string allowed;
    for (const auto& [name, item] : names) {
      if (node->IsScalar() && node->Scalar() == name) {
        value = item;
        return;
      }
      allowed += (allowed.empty() ? "" : ", ") + std::string(name);
    }
    context_.Error(
        node->Mark(), prefix_ + key,
        "expected one of " + allowed + (node->IsScalar() ? ", got '" + node->Scalar() + "'" : ""));
  }

  void Choice(const char* key, std::size_t& index, const std::vector<std::string>& names) {
    const YAML::Node* node = Find(key);
    if (node == nullptr) return;
    std::string allowed;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (node->IsScalar() && node->Scalar() == names[i]) {
        index = i;
        return;
      }
      allowed += (allowed.empty() ? "" : ", ") + names[i];
    }
    context_.Error(
        node->Mark(), prefix_ + key,
        "expected one of " + allowed + (node->IsScalar() ? ", got '" + node->Scalar() + "'" : ""));
  }

  template <typename S>
  void Section(const char* key, S& sub) {
    const YAML::Node* node = Find(key);
    if (node == nullptr) return;
    if (node->IsNull()) return;  // "section:" with nothing under it keeps the defaults
    if (!node->IsMap()) {
      context_.Error(node->Mark(), prefix_ + key, "expected a mapping of keys");
      return;
    }
    ParseSection(*node, prefix_ + key + ".", sub, context_);
  }

  // Reports the keys the schema does not know, with the closest known one.
  void ReportUnknown() const {
    for (const auto& key : order_) {
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      std::string reason = "unknown key";
      std::size_t best = 3;
      for (const auto& candidate : known_) {
        const std::size_t d = EditDistance(key, candidate);
        if (d < best) {
          best = d;
          reason = "unknown key (did you mean '" + candidate + "'?)";
        }
      }
      context_.Error(entries_.at(key).key.Mark(), prefix_ + key, reason);
    }
  }

 private:
  struct Entry {
    YAML::Node key;
    YAML::Node value;
  };

  const YAML::Node* Find(const char* key) {
    known_.emplace_back(key);
    auto it = entries_.find(key);
    if (it == entries_.end()) return nullptr;
    context_.marks[prefix_ + key] = it->second.key.Mark();
    return &it->second.value;
  }

  std::string prefix_;
  ParseContext& context_;
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
  std::vector<std::string> known_;
};

template <typename S>
void ParseSection(const YAML::Node& node, const std::string& prefix, S& options,
                  ParseContext& context) {
  ParseVisitor visitor(node, prefix, context);
  VisitOptions(visitor, options);
  visitor.ReportUnknown();
}

// Reports a failed Check() at the key it names, or at the nearest enclosing
// section the file has (a rule can fail on a default the file leaves out).
void ReportOptionError(const OptionError& e, const YAML::Node& root, ParseContext& context) {
  std::string path = e.field();
  YAML::Mark mark = root.Mark();
  while (!path.empty()) {
    if (auto it = context.marks.find(path); it != context.marks.end()) {
      mark = it->second;
      break;
    }
    const std::size_t dot = path.rfind('.');
    path = dot == std::string::npos ? "" : path.substr(0, dot);
  }
  context.Error(mark, e.field(), e.rule() + ", got " + e.value());
}

std::string FormatNumber(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

// Writes every key of the schema with its current value.
class EmitVisitor {
 public:
  explicit EmitVisitor(YAML::Emitter& out) : out_(out) {}

  void Field(const char* key, bool& value) { out_ << YAML::Key << key << YAML::Value << value; }
  void Field(const char* key, int& value) { out_ << YAML::Key << key << YAML::Value << value; }
  void Field(const char* key, std::int64_t& value) {
    out_ << YAML::Key << key << YAML::Value << value;
  }
  void Field(const char* key, std::uint64_t& value) {
    out_ << YAML::Key << key << YAML::Value << value;
  }
  void Field(const char* key, double& value) {
    out_ << YAML::Key << key << YAML::Value << FormatNumber(value);
  }
  void Field(const char* key, std::string& value) {
    out_ << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << value;
  }
  void Field(const char* key, std::vector<double>& value) {
    out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double v : value) out_ << FormatNumber(v);
    out_ << YAML::EndSeq;
  }
  void Field(const char* key, Eigen::Vector3d& value) {
    std::vector<double> list{value.x(), value.y(), value.z()};
    Field(key, list);
  }
  template <typename E>
  void Enum(const char* key, E& value, const EnumNames<E>& names) {
    for (const auto& [name, item] : names) {
      if (item == value) out_ << YAML::Key << key << YAML::Value << name;
    }
  }
  void Choice(const char* key, std::size_t& index, const std::vector<std::string>& names) {
    out_ << YAML::Key << key << YAML::Value << names.at(index);
  }
  template <typename S>
  void Section(const char* key, S& sub) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    VisitOptions(*this, sub);
    out_ << YAML::EndMap;
  }

 private:
  YAML::Emitter& out_;
};

}  // namespace

DaemonOptions ParseConfig(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(FileLine(source_name, e.mark.line + 1), "YAML syntax error: " + e.msg);
  }
  DaemonOptions options;
  if (root.IsNull()) return options;  // an empty file means all defaults
  ParseContext context{source_name, {}, {}};
  if (!root.IsMap()) {
    context.Error(root.Mark(), "", "the configuration must be a mapping of sections");
  } else {
    ParseSection(root, "", options, context);
  }
  // The options are checked once, complete; the error names its field.
  if (context.errors.empty()) {
    try {
      options.Check();
    } catch (const OptionError& e) {
      ReportOptionError(e, root, context);
    }
  }
  if (!context.errors.empty()) {
    std::string message;
    for (const auto& error : context.errors) message += (message.empty() ? "" : "\n") + error;
    throw InputError("", message);
  }
  return options;
}

void ApplyConfigOverride(DaemonOptions& options, const std::string& dotted_key,
                         const std::string& value, const std::string& source_name) {
  std::vector<std::string> path;
  for (std::size_t start = 0;;) {
    const std::size_t dot = dotted_key.find('.', start);
    path.push_back(dotted_key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node node(value);
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    YAML::Node map(YAML::NodeType::Map);
    map[*it] = node;
    node = map;
  }
  ParseContext context{source_name, {}, {}};
  ParseSection(node, "", options, context);
  if (!context.errors.empty()) {
    std::string message;
    for (const auto& error : context.errors) message += (message.empty() ? "" : "\n") + error;
    throw InputError("", message);
  }
}

DaemonOptions LoadConfigFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot read configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseConfig(text.str(), path.string());
}

std::string EffectiveConfigYaml(const DaemonOptions& options) {
  DaemonOptions copy = options;
  YAML::Emitter out;
  out << YAML::BeginMap;
  EmitVisitor visitor(out);
  VisitOptions(visitor, copy);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace edgecarve
