#include "daemon/frame_queue.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace edgecarve {
namespace {

constexpr DurationNs kSecond = kNanosPerSecond;

bool PublishSequence(FrameQueue& queue, std::uint64_t sequence) {
  Frame* frame = queue.Acquire(kSecond);
  EXPECT_NE(frame, nullptr);
  frame->sequence = sequence;
  frame->time_ns = static_cast<TimestampNs>(sequence) * 100 * kNanosPerMilli;
  return queue.Publish(kSecond);
}

TEST(FrameQueueTest, CoreDropsOldestDownToMaxLag) {
  FrameQueue queue(4, 2, /*lossless=*/false);
  for (std::uint64_t s = 0; s < 4; ++s) EXPECT_TRUE(PublishSequence(queue, s));
  EXPECT_EQ(queue.Depth(), 4U);
  const Frame* frame = queue.Take(0);
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->sequence, 2U);  // 0 and 1 dropped: oldest first, two kept
  EXPECT_EQ(queue.Counters().dropped_stale.load(), 2U);
  queue.Release();
  frame = queue.Take(0);
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->sequence, 3U);
  queue.Release();
  EXPECT_EQ(queue.Take(0), nullptr);
}

TEST(FrameQueueTest, ProducerNeverBlocksWhenTheCoreStops) {
  FrameQueue queue(4, 2, false);
  const auto start = std::chrono::steady_clock::now();
  int accepted = 0;
  for (std::uint64_t s = 0; s < 100; ++s) accepted += PublishSequence(queue, s) ? 1 : 0;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(500));
  EXPECT_EQ(accepted, 4);
  EXPECT_EQ(queue.Counters().dropped_full.load(), 96U);
  EXPECT_EQ(queue.Counters().max_depth.load(), 4U);
}

TEST(FrameQueueTest, CloseDrainsThenEnds) {
  FrameQueue queue(2, 2, false);
  EXPECT_TRUE(PublishSequence(queue, 7));
  queue.CloseProducer();
  EXPECT_FALSE(queue.Drained());
  const Frame* frame = queue.Take(kSecond);
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->sequence, 7U);
  queue.Release();
  EXPECT_EQ(queue.Take(kSecond), nullptr);
  EXPECT_TRUE(queue.Drained());
}

TEST(FrameQueueTest, LosslessModeDeliversEveryFrameInOrder) {
  constexpr std::uint64_t kFrames = 2000;
  FrameQueue queue(3, 1, /*lossless=*/true);
  std::thread camera([&] {
    for (std::uint64_t s = 0; s < kFrames; ++s) {
      Frame* frame = nullptr;
      while ((frame = queue.Acquire(kSecond)) == nullptr) {
      }
      frame->sequence = s;
      frame->image = GrayImage(8, 2);
      frame->image.pixels[0] = static_cast<std::uint8_t>(s);
      while (!queue.Publish(kSecond)) {
      }
    }
    queue.CloseProducer();
  });
  std::uint64_t expected = 0;
  while (const Frame* frame = queue.Take(kSecond)) {
    ASSERT_EQ(frame->sequence, expected);
    ASSERT_EQ(frame->image.pixels[0], static_cast<std::uint8_t>(expected));
    ++expected;
    if (expected % 97 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    queue.Release();
  }
  camera.join();
  EXPECT_EQ(expected, kFrames);
  EXPECT_EQ(queue.Counters().dropped_stale.load() + queue.Counters().dropped_full.load(), 0U);
}

TEST(FrameQueueTest, SlowCoreSeesIncreasingFramesAndEveryFrameIsAccounted) {
  constexpr std::uint64_t kFrames = 3000;
  FrameQueue queue(4, 2, false);
  std::uint64_t produced = 0;
  std::thread camera([&] {
    for (std::uint64_t s = 0; s < kFrames; ++s) {
      Frame* frame = queue.Acquire(0);
      ASSERT_NE(frame, nullptr);
      frame->sequence = s;
      queue.Publish(0);
      ++produced;
      if (s % 16 == 0) std::this_thread::yield();
    }
    queue.CloseProducer();
  });
  std::uint64_t last = 0;
  bool first = true;
  std::uint64_t processed = 0;
  while (const Frame* frame = queue.Take(kSecond)) {
    if (!first) {
      ASSERT_GT(frame->sequence, last);
    }
    first = false;
    last = frame->sequence;
    ++processed;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
    queue.Release();
  }
  camera.join();
  const auto& c = queue.Counters();
  EXPECT_EQ(produced, kFrames);
  EXPECT_EQ(c.published.load() + c.dropped_full.load(), kFrames);
  EXPECT_EQ(c.taken.load() + c.dropped_stale.load(), c.published.load());
  EXPECT_EQ(c.taken.load(), processed);
  EXPECT_GT(c.dropped_stale.load(), 0U);  // the core really fell behind
  EXPECT_LE(c.max_depth.load(), 4U);
}

}  // namespace
}  // namespace edgecarve
