// What every options struct shares (docs/DEVELOPING.md, "Options"):
//
// - Check() throws OptionError naming the failing field and its value, the
//   one error type of option checks in every module. A struct checks its
//   nested structs with CheckSection(), which puts the section in front of
//   the field ("klt" + "window_px" -> "klt.window_px"), so the configuration
//   layer finds the key of the file from the error alone.
// - The visitor through which a struct outside the daemon (a driver
//   backend's options) shows its fields to the configuration, without
//   knowing YAML.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.h"

namespace edgecarve {

// A rejected option. `field` is the dotted path of the field relative to
// the struct whose Check() threw, `value` its value as text, `rule` what it
// must be. what() is "field: rule, got value".
class OptionError : public InputError {
 public:
  OptionError(std::string field, std::string value, std::string rule);

  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

  // The same error seen from the enclosing struct: field "section.field".
  OptionError InSection(const std::string& section) const;

 private:
  std::string field_, value_, rule_;
};

// Values as they are written in a configuration file.
std::string OptionValueText(bool value);
std::string OptionValueText(int value);
std::string OptionValueText(long value);
std::string OptionValueText(long long value);
std::string OptionValueText(unsigned long value);
std::string OptionValueText(unsigned long long value);
std::string OptionValueText(double value);
std::string OptionValueText(const std::string& value);
std::string OptionValueText(const std::vector<double>& values);

// The error for `field` holding `value`, which breaks `rule`.
template <typename T>
OptionError BadOption(const std::string& field, const T& value, const std::string& rule) {
  return OptionError(field, OptionValueText(value), rule);
}

// Checks a nested options struct; its errors name "section.field".
template <typename S>
void CheckSection(const std::string& section, const S& options) {
  try {
    options.Check();
  } catch (const OptionError& e) {
    throw e.InSection(section);
  }
}

// The message of the error Check() throws, "" when the options are valid;
// for interfaces that report failures as strings (the drivers' lifecycle).
template <typename S>
std::string CheckMessage(const S& options) {
  try {
    options.Check();
  } catch (const OptionError& e) {
    return e.what();
  }
  return {};
}

// Predicates of the checks; NaN fails every one.
inline bool Finite(double v) { return std::isfinite(v); }
inline bool Positive(double v) { return Finite(v) && v > 0.0; }
inline bool NonNegative(double v) { return Finite(v) && v >= 0.0; }

// The field types an options struct may expose to configuration. Keys are
// the field names; units are the key's suffix (docs/DEVELOPING.md).
class OptionVisitor {
 public:
  virtual ~OptionVisitor() = default;
  virtual void Field(const char* key, bool& value) = 0;
  virtual void Field(const char* key, int& value) = 0;
  virtual void Field(const char* key, std::int64_t& value) = 0;
  virtual void Field(const char* key, double& value) = 0;
  virtual void Field(const char* key, std::string& value) = 0;
  // One of `names`; `index` is the position of the value in it.
  virtual void Choice(const char* key, std::size_t& index,
                      const std::vector<std::string>& names) = 0;
};

// An enumeration field through OptionVisitor::Choice.
template <typename E>
void VisitChoice(OptionVisitor& v, const char* key, E& value,
                 std::initializer_list<std::pair<const char*, E>> names) {
  std::vector<std::string> text;
  std::size_t index = 0;
  for (const auto& [name, item] : names) {
    if (item == value) index = text.size();
    text.emplace_back(name);
  }
  v.Choice(key, index, text);
  value = std::data(names)[index].second;
}

}  // namespace edgecarve
