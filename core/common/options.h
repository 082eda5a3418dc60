// What every options struct shares: the visitor through which a struct
// outside the daemon (a driver backend's options) shows its fields to the
// configuration, without knowing YAML.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace edgecarve {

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
