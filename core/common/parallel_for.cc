#include "core/common/parallel_for.h"

#include <algorithm>

namespace scn {

thread_local const ThreadPool* ThreadPool::current_pool_ = nullptr;

int DefaultThreads() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

int ResolveThreads(int threads) { return threads > 0 ? threads : DefaultThreads(); }

int64_t GrainFor(int64_t n, int threads, int64_t min_grain) {
  const int64_t chunks = 4 * static_cast<int64_t>(ResolveThreads(threads));
  return std::max<int64_t>({int64_t{1}, min_grain, (n + chunks - 1) / chunks});
}

ThreadPool::ThreadPool(int threads) { Reserve(ResolveThreads(threads)); }

ThreadPool::~ThreadPool() {
  std::lock_guard<std::mutex> grow(grow_mu_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

ThreadPool& ThreadPool::Shared() {
  // Never destroyed: a worker must not be joined during static destruction
  // while another static's destructor might still call ParallelFor.
  static ThreadPool* const pool = new ThreadPool(0);
  return *pool;
}

void ThreadPool::Reserve(int threads) {
  if (threads <= this->threads()) return;
  std::lock_guard<std::mutex> grow(grow_mu_);
  while (static_cast<int>(workers_.size()) + 1 < threads) {
    workers_.emplace_back([this] { WorkerLoop(); });
    num_workers_.store(static_cast<int>(workers_.size()), std::memory_order_release);
  }
}

void ThreadPool::Work(Job* job) {
  while (!job->failed.load(std::memory_order_relaxed)) {
    const int64_t b = job->next.fetch_add(job->grain, std::memory_order_relaxed);
    if (b >= job->n) return;
    const int64_t e = b + job->grain < job->n ? b + job->grain : job->n;
    absl::Status st = job->call(job->ctx, b, e);
    if (st.ok()) continue;
    bool expected = false;
    if (job->failed.compare_exchange_strong(expected, true, std::memory_order_acq_rel))
      job->error = std::move(st);
    return;
  }
}

void ThreadPool::Unlink(Job* job) {
  Job* prev = nullptr;
  for (Job* j = head_; j != nullptr; prev = j, j = j->link) {
    if (j != job) continue;
    (prev != nullptr ? prev->link : head_) = j->link;
    if (tail_ == j) tail_ = prev;
    j->link = nullptr;
    return;
  }
}

ThreadPool::Job* ThreadPool::FindJob() {
  Job* prev = nullptr;
  for (Job* j = head_; j != nullptr;) {
    Job* const following = j->link;
    if (j->next.load(std::memory_order_relaxed) >= j->n ||
        j->failed.load(std::memory_order_relaxed)) {
      // Nothing left to hand out: its caller finishes it.
      (prev != nullptr ? prev->link : head_) = following;
      if (tail_ == j) tail_ = prev;
      j->link = nullptr;
    } else if (j->refs < j->max_helpers) {
      return j;
    } else {
      prev = j;
    }
    j = following;
  }
  return nullptr;
}

void ThreadPool::Run(Job* job) {
  const int64_t chunks = (job->n + job->grain - 1) / job->grain;
  {
    std::lock_guard<std::mutex> lock(mu_);
    (tail_ != nullptr ? tail_->link : head_) = job;
    tail_ = job;
  }
  const int64_t wake = std::min<int64_t>(chunks - 1, job->max_helpers);
  if (wake >= num_workers_.load(std::memory_order_relaxed)) {
    work_cv_.notify_all();
  } else {
    for (int64_t i = 0; i < wake; ++i) work_cv_.notify_one();
  }
  {
    BodyScope scope(this);
    Work(job);
  }
  std::unique_lock<std::mutex> lock(mu_);
  Unlink(job);  // no new worker can enter it
  done_cv_.wait(lock, [job] { return job->refs == 0; });
}

void ThreadPool::WorkerLoop() {
  BodyScope scope(this);
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    Job* job = nullptr;
    work_cv_.wait(lock, [&] { return stop_ || (job = FindJob()) != nullptr; });
    if (stop_) return;
    ++job->refs;
    lock.unlock();
    Work(job);
    lock.lock();
    if (--job->refs == 0) done_cv_.notify_all();
  }
}

}  // namespace scn
