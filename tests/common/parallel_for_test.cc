#include "core/common/parallel_for.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace scn {
namespace {

TEST(ParallelForTest, CoversEveryIndexOnceInChunksOfAtMostGrain) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.threads(), 3);
  for (int64_t n : {0, 1, 2, 7, 64, 1000, 12345}) {
    std::vector<std::atomic<int>> hits(n);
    pool.ParallelFor(n, 13, [&](int64_t b, int64_t e) {
      EXPECT_LT(b, e);
      EXPECT_LE(e - b, 13);
      EXPECT_EQ(b % 13, 0);  // chunks start on grain boundaries
      for (int64_t i = b; i < e; ++i) hits[i]++;
    });
    for (int64_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << n << " " << i;
  }
}

TEST(ParallelForTest, ZeroAndOneElementRanges) {
  ThreadPool pool(2);
  int calls = 0;
  EXPECT_TRUE(pool.ParallelFor(0, 4,
                               [&](int64_t, int64_t) {
                                 ++calls;
                                 return absl::OkStatus();
                               })
                  .ok());
  EXPECT_EQ(calls, 0);
  const auto me = std::this_thread::get_id();
  EXPECT_TRUE(pool.ParallelFor(1, 4,
                               [&](int64_t b, int64_t e) {
                                 ++calls;
                                 EXPECT_EQ(b, 0);
                                 EXPECT_EQ(e, 1);
                                 EXPECT_EQ(std::this_thread::get_id(),
                                           me);  // too small to hand out
                                 return absl::OkStatus();
                               })
                  .ok());
  EXPECT_EQ(calls, 1);
  pool.ParallelFor(-5, 0, [&](int64_t, int64_t) { ++calls; });  // grain < 1 is 1
  EXPECT_EQ(calls, 1);
}

TEST(ParallelForTest, SingleThreadRunsInlineInOrder) {
  ThreadPool pool(1);
  const auto me = std::this_thread::get_id();
  std::vector<int64_t> begins;
  pool.ParallelFor(50, 7, [&](int64_t b, int64_t) {
    EXPECT_EQ(std::this_thread::get_id(), me);
    begins.push_back(b);
  });
  EXPECT_EQ(begins, (std::vector<int64_t>{0, 7, 14, 21, 28, 35, 42, 49}));
}

TEST(ParallelForTest, ErrorStopsHandingOutChunksAndIsReturned) {
  ThreadPool pool(1);  // deterministic: chunks run in order on the caller
  int ran = 0;
  const absl::Status st = pool.ParallelFor(100, 10, [&](int64_t b, int64_t) {
    ++ran;
    if (b == 30) return absl::InvalidArgumentError("chunk 30");
    if (b == 60) return absl::InternalError("chunk 60");
    return absl::OkStatus();
  });
  EXPECT_EQ(st, absl::InvalidArgumentError("chunk 30"));
  EXPECT_EQ(ran, 4);
}

TEST(ParallelForTest, ErrorStopsEarlyWithWorkers) {
  ThreadPool pool(3);
  std::atomic<int64_t> ran{0};
  std::atomic<bool> failed{false};
  const absl::Status st = pool.ParallelFor(100000, 1, [&](int64_t b, int64_t) {
    ran++;
    if (b == 0) {
      failed = true;
      return absl::NotFoundError("first");
    }
    // The other chunks take a millisecond each, so that a loaded machine
    // descheduling the failing thread lets only a few run before its error
    // is recorded (the bound below is on the pool, not on the scheduler).
    std::this_thread::sleep_for(std::chrono::milliseconds(failed ? 0 : 1));
    return absl::OkStatus();
  });
  EXPECT_EQ(st.code(), absl::StatusCode::kNotFound);
  // Index 0 is claimed first; after it fails every thread stops at its next
  // claim, so only the chunks already in flight run.
  EXPECT_LT(ran.load(), 1000);
}

TEST(ParallelForTest, EveryChunkFailingReturnsOneOfTheirErrors) {
  ThreadPool pool(2);
  const absl::Status st = pool.ParallelFor(
      64, 1, [](int64_t b, int64_t) { return absl::InternalError(std::to_string(b)); });
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
}

TEST(ParallelForTest, NestedCallOnTheSamePoolRunsInline) {
  ThreadPool pool(2);
  std::vector<std::atomic<int>> hits(40 * 40);
  const absl::Status st = pool.ParallelFor(40, 1, [&](int64_t ob, int64_t oe) {
    for (int64_t o = ob; o < oe; ++o) {
      const auto me = std::this_thread::get_id();
      pool.ParallelFor(40, 3, [&](int64_t b, int64_t e) {
        EXPECT_EQ(std::this_thread::get_id(), me);
        for (int64_t i = b; i < e; ++i) hits[o * 40 + i]++;
      });
    }
    return absl::OkStatus();
  });
  EXPECT_TRUE(st.ok());
  for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
}

TEST(ParallelForTest, ConcurrentCallersEachFinishTheirOwnLoop) {
  ThreadPool pool(2);
  std::vector<std::thread> callers;
  std::atomic<int64_t> total{0};
  for (int c = 0; c < 6; ++c)
    callers.emplace_back([&] {
      for (int rep = 0; rep < 200; ++rep) {
        std::atomic<int64_t> sum{0};
        pool.ParallelFor(100, 3, [&](int64_t b, int64_t e) {
          for (int64_t i = b; i < e; ++i) sum += i;
        });
        EXPECT_EQ(sum.load(), 4950);
        total += sum.load();
      }
    });
  for (auto& t : callers) t.join();
  EXPECT_EQ(total.load(), 6 * 200 * 4950);
}

TEST(ParallelForTest, MaxThreadsBoundsTheThreadsInALoop) {
  ThreadPool pool(4);
  std::mutex mu;
  std::vector<std::thread::id> seen;
  pool.ParallelFor(
      2000, 1,
      [&](int64_t, int64_t) {
        std::lock_guard<std::mutex> lock(mu);
        if (std::find(seen.begin(), seen.end(), std::this_thread::get_id()) == seen.end())
          seen.push_back(std::this_thread::get_id());
      },
      2);
  EXPECT_LE(seen.size(), 2u);
  EXPECT_GE(seen.size(), 1u);
}

TEST(ParallelForTest, SharedPoolGrowsToTheRequestedThreads) {
  std::vector<std::atomic<int>> hits(1000);
  const absl::Status st = ParallelFor(1000, 8, 5, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) hits[i]++;
    return absl::OkStatus();
  });
  EXPECT_TRUE(st.ok());
  EXPECT_GE(ThreadPool::Shared().threads(), 5);
  for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_EQ(ResolveThreads(0), DefaultThreads());
  EXPECT_GE(DefaultThreads(), 1);
}

TEST(ParallelForTest, GrainForBalancesAndRespectsTheMinimum) {
  EXPECT_EQ(GrainFor(0, 2), 1);
  EXPECT_EQ(GrainFor(80, 2), 10);  // 8 chunks on 2 threads
  EXPECT_EQ(GrainFor(81, 2), 11);
  EXPECT_EQ(GrainFor(80, 2, 32), 32);
}

}  // namespace
}  // namespace scn
