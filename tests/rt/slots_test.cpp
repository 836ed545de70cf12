// The listener -> loop hand-over (rt/slots.hpp): ring order and overflow, the latest slot's
// versions, the mailbox's hand-over and retirement.
#include <teleop/rt/slots.hpp>

#include <gtest/gtest.h>

#include <memory>
#include <thread>

namespace teleop::rt {
namespace {

TEST(SpscRing, PopsInOrderAndCountsWhatAFullRingDrops) {
  SpscRing<int, 4> ring;
  for (int i = 0; i < 6; ++i) ring.Push(i);
  EXPECT_EQ(ring.dropped(), 2u);  // 4 and 5: the newest are dropped, the queued kept.
  int value = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.Pop(value));
    EXPECT_EQ(value, i);
  }
  EXPECT_FALSE(ring.Pop(value));
}

TEST(SpscRing, AProducerThreadAndAConsumerLoseNothingWhileTheConsumerKeepsUp) {
  SpscRing<long, 1024> ring;
  constexpr long kCount = 200000;
  std::thread producer([&] {
    for (long i = 0; i < kCount; ++i) {
      while (!ring.Push(i)) std::this_thread::yield();
    }
  });
  long expected = 0, value = 0;
  while (expected < kCount) {
    if (ring.Pop(value)) {
      ASSERT_EQ(value, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_EQ(expected, kCount);
}

TEST(LatestSlot, GivesEachNewVersionOnceAndOnlyTheNewest) {
  LatestSlot<int> slot;
  unsigned long seen = 0;
  int out = 0;
  EXPECT_FALSE(slot.TryLoadNewer(out, seen));
  slot.Store(1);
  slot.Store(2);
  ASSERT_TRUE(slot.TryLoadNewer(out, seen));
  EXPECT_EQ(out, 2);
  EXPECT_FALSE(slot.TryLoadNewer(out, seen));
  slot.Store(3);
  ASSERT_TRUE(slot.TryLoadNewer(out, seen));
  EXPECT_EQ(out, 3);
}

TEST(Mailbox, TheLoopTakesThePendingObjectAndTheOldOneIsFreedOutsideTheLoop) {
  Mailbox<std::shared_ptr<int>> box;
  auto first = std::make_shared<int>(1);
  std::weak_ptr<int> first_alive = first;
  std::shared_ptr<int> current = std::move(first);
  box.Post(std::make_shared<int>(2));
  ASSERT_TRUE(box.TryTake(current));
  EXPECT_EQ(*current, 2);
  EXPECT_FALSE(first_alive.expired());  // Retired, not freed in the loop.
  box.Post(std::make_shared<int>(3));
  EXPECT_FALSE(box.TryTake(current));  // The retired one is not collected yet.
  box.Collect();
  EXPECT_TRUE(first_alive.expired());
  ASSERT_TRUE(box.TryTake(current));
  EXPECT_EQ(*current, 3);
}

}  // namespace
}  // namespace teleop::rt
