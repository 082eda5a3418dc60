// A small map from CGAL handles (by address) to indices, for graph work on
// one vertex's star or link, where a linear search per look-up made the
// manifold tests quadratic in the star. Internal to core/carving.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace edgecarve::carving_internal {

class AddressIndex {
 public:
  static constexpr std::uint32_t kNotFound = std::numeric_limits<std::uint32_t>::max();

  // Empties the index and sizes it for up to `entries` entries (open
  // addressing in a power-of-two table at least twice that size).
  void Reset(std::size_t entries) {
    bits_ = 3;
    while ((std::size_t{1} << bits_) < 2 * entries) ++bits_;
    mask_ = (std::size_t{1} << bits_) - 1;
    table_.assign(mask_ + 1, {nullptr, kNotFound});
  }

  // The index stored for `address`; when there is none, stores `index` and
  // returns it. At most `entries` (of Reset) addresses may be stored.
  std::uint32_t FindOrInsert(const void* address, std::uint32_t index) {
    std::size_t slot = Home(address);
    while (table_[slot].first != nullptr) {
      if (table_[slot].first == address) return table_[slot].second;
      slot = (slot + 1) & mask_;
    }
    table_[slot] = {address, index};
    return index;
  }

  std::uint32_t Find(const void* address) const {
    for (std::size_t slot = Home(address);; slot = (slot + 1) & mask_) {
      if (table_[slot].first == address) return table_[slot].second;
      if (table_[slot].first == nullptr) return kNotFound;
    }
  }

 private:
  // Fibonacci hashing; CGAL cells and vertices are far more than 16 bytes apart.
  std::size_t Home(const void* address) const {
    return static_cast<std::size_t>(
        ((reinterpret_cast<std::uintptr_t>(address) >> 4) * 0x9E3779B97F4A7C15ULL) >> (64 - bits_));
  }

  int bits_ = 3;
  std::size_t mask_ = 7;
  std::vector<std::pair<const void*, std::uint32_t>> table_;
};

}  // namespace edgecarve::carving_internal
