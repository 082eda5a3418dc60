#include "core/common/parallel.h"

#include <algorithm>
#include <thread>
#include <vector>

namespace edgecarve {

void ParallelFor(std::size_t count, int num_threads, const std::function<void(std::size_t)>& body,
                 std::size_t min_chunk) {
  if (count == 0) return;
  const std::size_t by_size = std::max<std::size_t>(1, count / std::max<std::size_t>(1, min_chunk));
  const std::size_t threads =
      std::min<std::size_t>(by_size, static_cast<std::size_t>(std::max(1, num_threads)));
  if (threads <= 1) {
    for (std::size_t i = 0; i < count; ++i) body(i);
    return;
  }
  const std::size_t chunk = (count + threads - 1) / threads;
  auto run = [&](std::size_t begin) {
    const std::size_t end = std::min(count, begin + chunk);
    for (std::size_t i = begin; i < end; ++i) body(i);
  };
  std::vector<std::thread> workers;
  workers.reserve(threads - 1);
  for (std::size_t t = 1; t < threads; ++t) workers.emplace_back(run, t * chunk);
  run(0);
  for (auto& worker : workers) worker.join();
}

}  // namespace edgecarve
