// Splits fuzz input into lines, as the line-oriented readers see them.
#pragma once

#include <string_view>
#include <vector>

namespace edgecarve::fuzz {

inline std::vector<std::string_view> SplitLines(std::string_view data) {
  std::vector<std::string_view> lines;
  while (!data.empty()) {
    const std::size_t nl = data.find('\n');
    lines.push_back(data.substr(0, nl));
    if (nl == std::string_view::npos) break;
    data.remove_prefix(nl + 1);
  }
  return lines;
}

}  // namespace edgecarve::fuzz
