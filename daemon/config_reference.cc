#include "daemon/config_reference.h"

#include <Eigen/Core>

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <set>
#include <sstream>
#include <type_traits>

#include "daemon/config_schema.h"

namespace edgecarve {
namespace {

std::string FormatNumber(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

std::string FormatList(const double* values, std::size_t count) {
  std::string text = "[";
  for (std::size_t i = 0; i < count; ++i) text += (i ? ", " : "") + FormatNumber(values[i]);
  return text + "]";
}

std::string YamlString(const std::string& value) {
  std::string text = "\"";
  for (char c : value) {
    if (c == '"' || c == '\\') text += '\\';
    text += c;
  }
  return text + "\"";
}

// The unit a key's name announces (docs/DEVELOPING.md: units in names).
std::string UnitFromSuffix(const std::string& key) {
  static const std::pair<const char*, const char*> kSuffixes[] = {
      {"_ns", "nanoseconds"}, {"_us", "microseconds"}, {"_ms", "milliseconds"}, {"_s", "seconds"},
      {"_hz", "Hz"},          {"_mps", "m/s"},         {"_radps", "rad/s"},     {"_rad", "radians"},
      {"_deg", "degrees"},    {"_m", "metres"},        {"_px", "pixels"},       {"_db", "dB"},
      {"_bytes", "bytes"}};
  for (const auto& [suffix, unit] : kSuffixes) {
    const std::string s = suffix;
    if (key.size() > s.size() && key.compare(key.size() - s.size(), s.size(), s) == 0) return unit;
  }
  return "";
}

bool Matches(const std::string& pattern, const std::string& path) {
  std::istringstream p(pattern), k(path);
  std::string ps, ks;
  while (true) {
    const bool more_p = static_cast<bool>(std::getline(p, ps, '.'));
    const bool more_k = static_cast<bool>(std::getline(k, ks, '.'));
    if (!more_p || !more_k) return more_p == more_k;
    if (ps != "*" && ps != ks) return false;
  }
}

// The most specific entry for `path`: an exact one before a pattern.
const ConfigKeyText* FindText(const std::string& path) {
  const ConfigKeyText* found = nullptr;
  for (const ConfigKeyText& entry : AllConfigKeyTexts()) {
    if (!Matches(entry.pattern, path)) continue;
    if (path == entry.pattern) return &entry;
    if (found == nullptr) found = &entry;
  }
  return found;
}

// Collects one ConfigKeyReference per key of the schema.
class ReferenceVisitor {
 public:
  explicit ReferenceVisitor(std::vector<ConfigKeyReference>& out) : out_(out) {}

  template <typename T>
  void Field(const char* key, T& value) {
    if constexpr (std::is_same_v<T, bool>) {
      Add(key, "boolean", value ? "true" : "false");
    } else if constexpr (std::is_same_v<T, double>) {
      Add(key, "number", FormatNumber(value));
    } else if constexpr (std::is_integral_v<T> && std::is_unsigned_v<T>) {
      Add(key, "non-negative integer", std::to_string(value));
    } else if constexpr (std::is_integral_v<T>) {
      Add(key, "integer", std::to_string(value));
    } else if constexpr (std::is_same_v<T, std::string>) {
      Add(key, "string", YamlString(value));
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      Add(key, "list of numbers", FormatList(value.data(), value.size()));
    } else {
      static_assert(std::is_same_v<T, Eigen::Vector3d>, "a schema field type without reference");
      Add(key, "list of 3 numbers [x, y, z]", FormatList(value.data(), 3));
    }
  }

  template <typename E>
  void Enum(const char* key, E& value, const EnumNames<E>& names) {
    std::vector<std::string> choices;
    std::string current;
    for (const auto& [name, item] : names) {
      choices.emplace_back(name);
      if (item == value) current = name;
    }
    Add(key, "one of", current);
    out_.back().choices = std::move(choices);
  }

  void Choice(const char* key, std::size_t& index, const std::vector<std::string>& names) {
    Add(key, "one of", names.at(index));
    out_.back().choices = names;
  }

  template <typename S>
  void Section(const char* key, S& sub) {
    const std::string saved = prefix_;
    prefix_ += std::string(key) + ".";
    VisitOptions(*this, sub);
    prefix_ = saved;
  }

 private:
  void Add(const char* key, const char* type, std::string default_value) {
    ConfigKeyReference ref;
    ref.path = prefix_ + key;
    ref.type = type;
    ref.default_value = std::move(default_value);
    const ConfigKeyText* text = FindText(ref.path);
    ref.unit = text != nullptr && !text->unit.empty() ? text->unit : UnitFromSuffix(key);
    if (text != nullptr) ref.description = text->text;
    out_.push_back(std::move(ref));
  }

  std::vector<ConfigKeyReference>& out_;
  std::string prefix_;
};

// scdoc treats these as formatting; everything generated is escaped.
std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\\' || c == '*' || c == '_') out += '\\';
    out += c;
  }
  return out;
}

std::string SectionOf(const std::string& path) {
  const std::size_t dot = path.rfind('.');
  return dot == std::string::npos ? "" : path.substr(0, dot);
}

template <typename B>
void AddBackendTexts(const std::string& section, const std::vector<B>& backends,
                     std::vector<ConfigKeyText>& out) {
  for (const B& b : backends) {
    for (const OptionText& t : b.info.texts) {
      out.push_back({section + b.info.name + "." + t.key, t.unit, t.text});
    }
  }
}

}  // namespace

const std::vector<ConfigKeyText>& AllConfigKeyTexts() {
  static const std::vector<ConfigKeyText> texts = [] {
    std::vector<ConfigKeyText> all = ConfigKeyTexts();
    const BackendRegistry& r = BuiltInBackends();
    AddBackendTexts("sources.", r.Drives(), all);
    AddBackendTexts("sources.camera.", r.Cameras(), all);
    AddBackendTexts("sources.gnss.", r.Gnss(), all);
    AddBackendTexts("sources.can.", r.Can(), all);
    return all;
  }();
  return texts;
}

std::vector<ConfigKeyReference> ConfigReference() {
  DaemonOptions defaults;
  std::vector<ConfigKeyReference> keys;
  ReferenceVisitor visitor(keys);
  VisitOptions(visitor, defaults);
  return keys;
}

std::vector<std::string> UnusedConfigDescriptions() {
  const std::vector<ConfigKeyReference> keys = ConfigReference();
  std::vector<std::string> unused;
  for (const ConfigKeyText& entry : AllConfigKeyTexts()) {
    bool used = false;
    for (const ConfigKeyReference& key : keys) used = used || Matches(entry.pattern, key.path);
    if (!used) unused.emplace_back(entry.pattern);
  }
  return unused;
}

std::string ConfigReferenceScdoc() {
  std::string out;
  std::string section = "-";
  for (const ConfigKeyReference& key : ConfigReference()) {
    if (const std::string s = SectionOf(key.path); s != section) {
      section = s;
      out += "## " + Escape(s.empty() ? "Top level" : s) + "\n\n";
    }
    // "*path* = default" starts every entry: the tests read the keys and
    // defaults back from these lines of the rendered page.
    out += "*" + Escape(key.path) + "* = " + Escape(key.default_value) + "\n";
    std::string type = key.type;
    type[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(type[0])));
    std::string line = "\t" + type;
    if (!key.unit.empty()) line += " (" + Escape(key.unit) + ")";
    if (!key.choices.empty()) {
      line += ": ";
      for (std::size_t i = 0; i < key.choices.size(); ++i) {
        line += (i ? ", " : "") + std::string("*") + Escape(key.choices[i]) + "*";
      }
    }
    out += line + ".";
    if (!key.description.empty()) out += " " + Escape(key.description);
    out += "\n\n";
  }
  return out;
}

}  // namespace edgecarve
