// One description per stats struct. A struct's counters are listed once, in
// a field-list macro whose entries are
//
//   X(type, name, how, "what it counts")
//
// with `how` either kSum (added up when two values are summed: counts and
// times of one update or frame) or kState (the state after the last update:
// a sum leaves it alone). The macros below derive from that one list the
// struct's members, the sum of two values, an atomic mirror (for counters
// written by one thread and read by others without locks), the store into
// the mirror and the JSON object of a plain or mirrored value, whose keys are
// the field names. Header-only and without dependencies: JSON is written into
// whatever object the caller names `json` (nlohmann::json in the daemon).
//
//   #define EDGECARVE_FOO_FIELDS(X) X(std::uint64_t, frames, kSum, "frames seen")
//   struct Foo { EDGECARVE_FOO_FIELDS(EDGECARVE_STATS_MEMBER) };
//   void Add(const Foo& from, Foo* to) { EDGECARVE_FOO_FIELDS(EDGECARVE_STATS_ADD) }
#pragma once

#include <atomic>

namespace edgecarve::stats_fields {

enum How { kSum, kState };

}  // namespace edgecarve::stats_fields

// A plain member, zero-initialised.
#define EDGECARVE_STATS_MEMBER(type, name, how, doc) type name = 0;
// to->name += from.name for kSum fields (in a scope with `from` and `to`).
#define EDGECARVE_STATS_ADD(type, name, how, doc)                                  \
  if constexpr (::edgecarve::stats_fields::how == ::edgecarve::stats_fields::kSum) \
    to->name += from.name;
// An atomic member of the mirror.
#define EDGECARVE_STATS_ATOMIC(type, name, how, doc) std::atomic<type> name{0};
// to->name.store(from.name) into the mirror (relaxed: independent counters).
#define EDGECARVE_STATS_STORE(type, name, how, doc) \
  to->name.store(from.name, std::memory_order_relaxed);
// json["name"] = from.name, from a plain value or from the mirror.
#define EDGECARVE_STATS_JSON(type, name, how, doc) json[#name] = from.name;
#define EDGECARVE_STATS_JSON_ATOMIC(type, name, how, doc) \
  json[#name] = from.name.load(std::memory_order_relaxed);
