// Test helper for configurations that name backends: which of them this
// build leaves out (EDGECARVE_WITH_<NAME>, docs/DEVELOPING.md "Backends").
#pragma once

#include <regex>
#include <string>
#include <vector>

#include "drivers/registry/backend_registry.h"

namespace edgecarve::testing {

// Backends a configuration text selects ("driver: NAME") that this build
// does not have; such a file cannot validate here.
inline std::vector<std::string> UnbuiltBackends(const std::string& text) {
  const BackendRegistry& r = BuiltInBackends();
  std::vector<std::string> missing;
  const std::regex driver(R"(driver:\s*([a-z0-9_]+))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), driver);
       it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1];
    if (name != "none" && !r.FindCamera(name) && !r.FindGnss(name) && !r.FindCan(name)) {
      missing.push_back(name);
    }
  }
  return missing;
}

}  // namespace edgecarve::testing
