// Location of the committed CAN golden data (tests/data/can).
#pragma once

#include <filesystem>
#include <string>

namespace edgecarve {

inline std::filesystem::path CanTestData(const std::string& name) {
  return std::filesystem::path(EDGECARVE_SOURCE_DIR) / "tests/data/can" / name;
}

}  // namespace edgecarve
