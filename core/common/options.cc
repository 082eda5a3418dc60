#include "core/common/options.h"

#include <cstdio>

namespace edgecarve {

OptionError::OptionError(std::string field, std::string value, std::string rule)
    : InputError(field, rule + ", got " + value),
      field_(std::move(field)),
      value_(std::move(value)),
      rule_(std::move(rule)) {}

OptionError OptionError::InSection(const std::string& section) const {
  return OptionError(section + "." + field_, value_, rule_);
}

std::string OptionValueText(bool value) { return value ? "true" : "false"; }
std::string OptionValueText(int value) { return std::to_string(value); }
std::string OptionValueText(long value) { return std::to_string(value); }
std::string OptionValueText(long long value) { return std::to_string(value); }
std::string OptionValueText(unsigned long value) { return std::to_string(value); }
std::string OptionValueText(unsigned long long value) { return std::to_string(value); }

std::string OptionValueText(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

std::string OptionValueText(const std::string& value) { return "\"" + value + "\""; }

std::string OptionValueText(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    text += (i ? ", " : "") + OptionValueText(values[i]);
  }
  return text + "]";
}

}  // namespace edgecarve
