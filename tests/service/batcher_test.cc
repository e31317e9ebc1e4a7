#include "server/batcher.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace scn::service {
namespace {

using namespace std::chrono_literals;

// Records every executed batch; optionally blocks until released.
struct Recorder {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::vector<std::string>> batches;  // keys per batch
  std::vector<int64_t> batch_rows;
  bool gate_open = true;
  int completed = 0;
  std::vector<absl::Status> statuses;

  Batcher::Executor Executor() {
    return [this](std::vector<QueryJob>* jobs) {
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [this] { return gate_open; });
        std::vector<std::string> keys;
        int64_t rows = 0;
        for (auto& j : *jobs) {
          keys.push_back(j.key);
          rows += j.rows;
        }
        batches.push_back(keys);
        batch_rows.push_back(rows);
      }
      for (auto& j : *jobs) j.Complete(absl::OkStatus(), {});
    };
  }

  QueryJob Job(const std::string& key, int64_t rows) {
    QueryJob j;
    j.key = key;
    j.rows = rows;
    j.done = [this](const absl::Status& st, QueryOutput&&) {
      std::lock_guard<std::mutex> lock(mu);
      ++completed;
      statuses.push_back(st);
      cv.notify_all();
    };
    return j;
  }

  void WaitCompleted(int n) {
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, 10s, [&] { return completed >= n; })) << completed << " of " << n;
  }
  void SetGate(bool open) {
    std::lock_guard<std::mutex> lock(mu);
    gate_open = open;
    cv.notify_all();
  }
};

TEST(Batcher, IdleWorkerRunsAJobAtOnce) {
  Recorder r;
  BatcherOptions o;
  o.workers = 1;
  o.max_delay_us = 2'000'000;  // would be 2 s if it waited
  Batcher b(o, r.Executor());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(b.Submit(r.Job("k", 10)).ok());
  r.WaitCompleted(1);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
}

TEST(Batcher, MergesSameKeyWhileBusyAndKeepsKeysApart) {
  Recorder r;
  BatcherOptions o;
  o.workers = 1;
  o.max_delay_us = 1000;
  o.max_batch_rows = 100;
  Batcher b(o, r.Executor());
  r.SetGate(false);
  ASSERT_TRUE(b.Submit(r.Job("first", 1)).ok());  // occupies the worker
  std::this_thread::sleep_for(50ms);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(b.Submit(r.Job("a", 10)).ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(b.Submit(r.Job("b", 10)).ok());
  EXPECT_EQ(b.queued_jobs(), 8);
  EXPECT_EQ(b.queued_rows(), 80);
  r.SetGate(true);
  r.WaitCompleted(9);
  std::lock_guard<std::mutex> lock(r.mu);
  ASSERT_EQ(r.batches.size(), 3u);
  EXPECT_EQ(r.batches[1], std::vector<std::string>(5, "a"));  // oldest group first
  EXPECT_EQ(r.batches[2], std::vector<std::string>(3, "b"));
}

TEST(Batcher, SplitsAtMaxBatchRows) {
  Recorder r;
  BatcherOptions o;
  o.workers = 1;
  o.max_delay_us = 1000;
  o.max_batch_rows = 25;
  Batcher b(o, r.Executor());
  r.SetGate(false);
  ASSERT_TRUE(b.Submit(r.Job("first", 1)).ok());
  std::this_thread::sleep_for(50ms);
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(b.Submit(r.Job("a", 10)).ok());
  ASSERT_TRUE(b.Submit(r.Job("a", 1000)).ok());  // larger than a batch: runs alone
  r.SetGate(true);
  r.WaitCompleted(8);
  std::lock_guard<std::mutex> lock(r.mu);
  for (size_t i = 0; i < r.batch_rows.size(); ++i)
    EXPECT_TRUE(r.batch_rows[i] <= 25 || r.batches[i].size() == 1) << i;
  EXPECT_EQ(r.batch_rows.back(), 1000);
}

TEST(Batcher, FullQueueFailsFastWithResourceExhausted) {
  Recorder r;
  BatcherOptions o;
  o.workers = 1;
  o.max_queued_jobs = 2;
  o.max_queued_rows = 1000;
  Batcher b(o, r.Executor());
  r.SetGate(false);
  ASSERT_TRUE(b.Submit(r.Job("first", 1)).ok());
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(b.Submit(r.Job("a", 1)).ok());
  ASSERT_TRUE(b.Submit(r.Job("a", 1)).ok());
  absl::Status st = b.Submit(r.Job("a", 1));
  EXPECT_EQ(st.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(st.message().find("queue is full"), std::string::npos) << st;
  // Rows: a job that would overflow the row budget is refused too.
  Recorder r2;
  BatcherOptions o2;
  o2.workers = 1;
  o2.max_queued_rows = 100;
  Batcher b2(o2, r2.Executor());
  r2.SetGate(false);
  ASSERT_TRUE(b2.Submit(r2.Job("first", 1)).ok());
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(b2.Submit(r2.Job("a", 60)).ok());
  EXPECT_EQ(b2.Submit(r2.Job("a", 60)).code(), absl::StatusCode::kResourceExhausted);
  r.SetGate(true);
  r2.SetGate(true);
}

TEST(Batcher, CancelledAndExpiredJobsSkipTheExecutor) {
  Recorder r;
  BatcherOptions o;
  o.workers = 1;
  Batcher b(o, r.Executor());
  r.SetGate(false);
  ASSERT_TRUE(b.Submit(r.Job("first", 1)).ok());
  std::this_thread::sleep_for(50ms);
  auto cancelled = std::make_shared<std::atomic<bool>>(true);
  QueryJob c = r.Job("c", 1);
  c.cancelled = cancelled;
  ASSERT_TRUE(b.Submit(std::move(c)).ok());
  QueryJob d = r.Job("d", 1);
  d.deadline = Clock::now() + 1ms;
  ASSERT_TRUE(b.Submit(std::move(d)).ok());
  std::this_thread::sleep_for(20ms);
  r.SetGate(true);
  r.WaitCompleted(3);
  std::lock_guard<std::mutex> lock(r.mu);
  EXPECT_EQ(r.batches.size(), 1u);  // only "first" ran
  int cancelled_n = 0, expired_n = 0;
  for (const auto& s : r.statuses) {
    cancelled_n += s.code() == absl::StatusCode::kCancelled;
    expired_n += s.code() == absl::StatusCode::kDeadlineExceeded;
  }
  EXPECT_EQ(cancelled_n, 1);
  EXPECT_EQ(expired_n, 1);
}

TEST(Batcher, ExecutorExceptionsBecomeInternalErrors) {
  std::atomic<int> internal{0};
  BatcherOptions o;
  o.workers = 1;
  Batcher b(o, [](std::vector<QueryJob>*) { throw std::runtime_error("boom"); });
  QueryJob j;
  j.key = "k";
  j.rows = 1;
  std::atomic<bool> done{false};
  j.done = [&](const absl::Status& st, QueryOutput&&) {
    if (st.code() == absl::StatusCode::kInternal && st.message().find("boom") != std::string::npos)
      ++internal;
    done = true;
  };
  ASSERT_TRUE(b.Submit(std::move(j)).ok());
  for (int i = 0; i < 200 && !done; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(internal.load(), 1);
}

TEST(Batcher, StopRunsWhatIsQueuedThenRefuses) {
  Recorder r;
  BatcherOptions o;
  o.workers = 2;
  o.max_delay_us = 100'000;
  Batcher b(o, r.Executor());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(b.Submit(r.Job("k" + std::to_string(i % 3), 1)).ok());
  b.Stop();
  EXPECT_EQ(r.completed, 10);
  EXPECT_EQ(b.Submit(r.Job("k", 1)).code(), absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace scn::service
