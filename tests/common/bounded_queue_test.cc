#include "core/common/bounded_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

namespace scn {
namespace {

using std::chrono::milliseconds;

TEST(BoundedQueueTest, FifoUpToCapacity) {
  BoundedQueue<int> q(3);
  EXPECT_EQ(q.capacity(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(q.TryPush(int{i}));
  EXPECT_FALSE(q.TryPush(3));  // full
  EXPECT_EQ(q.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(q.Pop(), i);
  EXPECT_EQ(q.TryPop(), std::nullopt);
  // Wraps around the ring.
  for (int round = 0; round < 5; ++round) {
    EXPECT_TRUE(q.Push(round));
    EXPECT_TRUE(q.Push(round + 100));
    EXPECT_EQ(q.Pop(), round);
    EXPECT_EQ(q.Pop(), round + 100);
  }
}

TEST(BoundedQueueTest, CloseDrainsThenReturnsEmpty) {
  BoundedQueue<std::unique_ptr<int>> q(4);
  EXPECT_TRUE(q.Push(std::make_unique<int>(1)));
  EXPECT_TRUE(q.Push(std::make_unique<int>(2)));
  q.Close();
  q.Close();  // idempotent
  EXPECT_TRUE(q.closed());
  EXPECT_FALSE(q.Push(std::make_unique<int>(3)));
  auto v = std::make_unique<int>(4);
  EXPECT_FALSE(q.TryPush(std::move(v)));
  EXPECT_NE(v, nullptr);  // a refused TryPush leaves the value
  EXPECT_EQ(*q.Pop().value(), 1);
  EXPECT_EQ(*q.PopFor(milliseconds(1)).value(), 2);
  EXPECT_EQ(q.Pop(), std::nullopt);
  EXPECT_EQ(q.PopFor(milliseconds(1)), std::nullopt);
}

TEST(BoundedQueueTest, PopForTimesOutOnAnOpenEmptyQueue) {
  BoundedQueue<int> q(1);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(q.PopFor(milliseconds(20)), std::nullopt);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, milliseconds(20));
  EXPECT_FALSE(q.closed());
}

TEST(BoundedQueueTest, PushBlocksWhileFullUntilAPop) {
  BoundedQueue<int> q(1);
  ASSERT_TRUE(q.Push(1));
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    EXPECT_TRUE(q.Push(2));
    pushed = true;
  });
  // The producer cannot get past a full queue: the item stays queued alone.
  EXPECT_EQ(q.PopFor(milliseconds(5000)), 1);
  producer.join();
  EXPECT_TRUE(pushed.load());
  EXPECT_EQ(q.TryPop(), 2);
}

TEST(BoundedQueueTest, CloseWakesBlockedProducersAndConsumers) {
  BoundedQueue<int> full(1), empty(1);
  ASSERT_TRUE(full.Push(0));
  std::thread producer([&] { EXPECT_FALSE(full.Push(1)); });
  std::thread consumer([&] { EXPECT_EQ(empty.Pop(), std::nullopt); });
  full.Close();
  empty.Close();
  producer.join();
  consumer.join();
  EXPECT_EQ(full.Pop(), 0);
  EXPECT_EQ(full.Pop(), std::nullopt);
}

TEST(BoundedQueueTest, ManyProducersManyConsumersDeliverEveryItemOnce) {
  constexpr int kProducers = 4, kConsumers = 3, kPerProducer = 5000;
  BoundedQueue<int> q(8);
  std::vector<std::atomic<int>> seen(kProducers * kPerProducer);
  std::vector<std::thread> producers, consumers;
  for (int p = 0; p < kProducers; ++p)
    producers.emplace_back([&, p] {
      for (int i = 0; i < kPerProducer; ++i) EXPECT_TRUE(q.Push(p * kPerProducer + i));
    });
  for (int c = 0; c < kConsumers; ++c)
    consumers.emplace_back([&] {
      int last[kProducers] = {-1, -1, -1, -1};
      while (auto v = q.Pop()) {
        seen[*v]++;
        // FIFO: one producer's items reach one consumer in push order.
        const int p = *v / kPerProducer;
        EXPECT_GT(*v, last[p]);
        last[p] = *v;
      }
    });
  for (auto& t : producers) t.join();
  q.Close();
  for (auto& t : consumers) t.join();
  for (const auto& s : seen) ASSERT_EQ(s.load(), 1);
}

}  // namespace
}  // namespace scn
