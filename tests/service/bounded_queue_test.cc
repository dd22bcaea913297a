// BoundedQueue: never grows past its capacity, refuses or drops as asked, wakes consumers on close,
// and hands every item to exactly one consumer.
#include "deformd/service/bounded_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace deformd::service {
namespace {

TEST(BoundedQueue, ZeroCapacityIsRejectedWithMessage) {
  try {
    BoundedQueue<int> q(0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "BoundedQueue: capacity must be at least 1");
  }
}

TEST(BoundedQueue, TryPushRefusesWhenFullAndKeepsOrder) {
  BoundedQueue<int> q(2);
  EXPECT_TRUE(q.TryPush(1));
  EXPECT_TRUE(q.TryPush(2));
  EXPECT_FALSE(q.TryPush(3));
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(q.refused(), 1u);
  EXPECT_EQ(q.TryPop(), 1);
  EXPECT_EQ(q.TryPop(), 2);
  EXPECT_EQ(q.TryPop(), std::nullopt);
}

TEST(BoundedQueue, PushDropOldestKeepsTheLatest) {
  BoundedQueue<int> q(2);
  for (int i = 1; i <= 5; ++i) {
    EXPECT_TRUE(q.PushDropOldest(i));
  }
  EXPECT_EQ(q.dropped(), 3u);
  EXPECT_EQ(q.TryPop(), 4);
  EXPECT_EQ(q.TryPop(), 5);
}

TEST(BoundedQueue, CloseWakesABlockedConsumerAndDrainsFirst) {
  BoundedQueue<int> q(4);
  q.TryPush(7);
  q.Close();
  EXPECT_FALSE(q.TryPush(8));
  EXPECT_EQ(q.Pop(), 7);
  EXPECT_EQ(q.Pop(), std::nullopt);

  BoundedQueue<int> empty(1);
  std::thread closer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    empty.Close();
  });
  EXPECT_EQ(empty.Pop(), std::nullopt);  // Returns because of Close, not a timeout.
  closer.join();
}

TEST(BoundedQueue, PopForReturnsNothingWhenEmpty) {
  BoundedQueue<int> q(1);
  EXPECT_EQ(q.PopFor(std::chrono::milliseconds(1)), std::nullopt);
}

TEST(BoundedQueue, EveryItemReachesExactlyOneConsumer) {
  constexpr int kItems = 20000;
  BoundedQueue<int> q(64);
  std::atomic<long long> sum{0};
  std::atomic<int> count{0};
  std::vector<std::thread> consumers;
  consumers.reserve(3);
  for (int c = 0; c < 3; ++c) {
    consumers.emplace_back([&] {
      while (auto item = q.Pop()) {
        sum += *item;
        ++count;
      }
    });
  }
  std::thread producer([&] {
    for (int i = 1; i <= kItems; ++i) {
      while (!q.TryPush(i)) {
        std::this_thread::yield();
      }
    }
    q.Close();
  });
  producer.join();
  for (auto& t : consumers) {
    t.join();
  }
  EXPECT_EQ(count.load(), kItems);
  EXPECT_EQ(sum.load(), static_cast<long long>(kItems) * (kItems + 1) / 2);
}

TEST(BoundedQueue, TakeIfRemovesWhatMatchesOldestFirstAndKeepsTheOrderOfTheRest) {
  BoundedQueue<int> q(8);
  for (int i = 1; i <= 6; ++i) q.TryPush(i);
  EXPECT_EQ(q.TakeIf([](int v) { return v % 2 == 0; }), (std::vector<int>{2, 4, 6}));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_TRUE(q.TakeIf([](int) { return false; }).empty());
  EXPECT_TRUE(q.TryPush(7));  // The room taken is free again.
  q.Close();
  EXPECT_EQ(q.TakeIf([](int v) { return v == 7; }), (std::vector<int>{7}));  // Closed, still.
  EXPECT_EQ(q.Pop(), 1);
  EXPECT_EQ(q.Pop(), 3);
  EXPECT_EQ(q.Pop(), 5);
  EXPECT_EQ(q.Pop(), std::nullopt);
}

}  // namespace
}  // namespace deformd::service
