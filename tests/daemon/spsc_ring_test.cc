#include "daemon/spsc_ring.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

namespace edgecarve {
namespace {

TEST(SpscRingTest, CapacityIsExact) {
  for (std::size_t n : {1, 3, 4, 33, 100}) {
    SpscRing<int> ring(n);
    std::size_t pushed = 0;
    while (ring.TryPush(static_cast<int>(pushed))) ++pushed;
    EXPECT_EQ(pushed, n);
    EXPECT_EQ(ring.SizeApprox(), n);
    EXPECT_EQ(*ring.TryPop(), 0);
    EXPECT_TRUE(ring.TryPush(-1));  // exactly one slot came back
    EXPECT_FALSE(ring.TryPush(-2));
  }
}

TEST(SpscRingTest, FifoOrderAndWrapAround) {
  SpscRing<int> ring(3);
  int next_in = 0;
  int next_out = 0;
  for (int round = 0; round < 50; ++round) {
    while (ring.TryPush(next_in)) ++next_in;
    ASSERT_NE(ring.Front(), nullptr);
    EXPECT_EQ(*ring.Front(), next_out);
    for (int k = 0; k < 2; ++k) EXPECT_EQ(*ring.TryPop(), next_out++);
  }
  while (auto v = ring.TryPop()) EXPECT_EQ(*v, next_out++);
  EXPECT_EQ(next_in, next_out);
  EXPECT_EQ(ring.Front(), nullptr);
}

TEST(SpscRingTest, TwoThreadsTransferEverythingInOrder) {
  constexpr std::uint64_t kCount = 200000;
  SpscRing<std::uint64_t> ring(64);
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount;) {
      if (ring.TryPush(i)) ++i;
    }
  });
  std::uint64_t expected = 0;
  std::uint64_t sum = 0;
  while (expected < kCount) {
    if (auto v = ring.TryPop()) {
      ASSERT_EQ(*v, expected);
      sum += *v;
      ++expected;
    }
  }
  producer.join();
  EXPECT_EQ(sum, kCount * (kCount - 1) / 2);
}

}  // namespace
}  // namespace edgecarve
