#include "drivers/registry/backend_registry.h"

namespace edgecarve {

BackendOptionSet::BackendOptionSet(const BackendOptionSet& other) { *this = other; }

BackendOptionSet& BackendOptionSet::operator=(const BackendOptionSet& other) {
  if (this == &other) return *this;
  entries_.clear();
  for (const auto& [name, options] : other.entries_) entries_.emplace_back(name, options->Clone());
  return *this;
}

BackendOptions* BackendOptionSet::Find(const std::string& name) {
  for (auto& [entry_name, options] : entries_) {
    if (entry_name == name) return options.get();
  }
  return nullptr;
}

const BackendOptions* BackendOptionSet::Find(const std::string& name) const {
  return const_cast<BackendOptionSet*>(this)->Find(name);
}

}  // namespace edgecarve
