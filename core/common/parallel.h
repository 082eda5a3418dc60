// Deterministic parallel-for over an index range.
//
// The caller gives each index its own output slot, so results never depend on
// the number of threads or on scheduling: the range is split into contiguous
// chunks, one per thread, and the calling thread runs the first chunk. Threads
// live only for the duration of one call (no pool, no global state).
#pragma once

#include <cstddef>
#include <functional>

namespace edgecarve {

// Calls body(i) for every i in [0, count), using up to num_threads threads
// (<= 1: inline on the caller). Chunks smaller than min_chunk indices are not
// split further, so tiny ranges run inline. body must not throw.
void ParallelFor(std::size_t count, int num_threads, const std::function<void(std::size_t)>& body,
                 std::size_t min_chunk = 64);

}  // namespace edgecarve
