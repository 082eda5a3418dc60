#include "core/common/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace edgecarve {
namespace {

TEST(ParallelForTest, VisitsEveryIndexOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> visits(1000);
    ParallelFor(
        visits.size(), threads, [&](std::size_t i) { visits[i]++; }, 16);
    for (const auto& v : visits) EXPECT_EQ(v.load(), 1) << threads << " threads";
  }
  int calls = 0;
  ParallelFor(0, 4, [&](std::size_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace edgecarve
