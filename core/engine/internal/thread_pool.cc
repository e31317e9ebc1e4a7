#include "core/engine/internal/thread_pool.h"

namespace scn::internal {

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::Work(Job* job) {
  for (;;) {
    const int64_t b = job->next.fetch_add(job->grain, std::memory_order_relaxed);
    if (b >= job->n) return;
    const int64_t e = b + job->grain < job->n ? b + job->grain : job->n;
    job->call(job->ctx, b, e);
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

void ThreadPool::Run(Job* job) {
  const int64_t chunks = (job->n + job->grain - 1) / job->grain;
  {
    std::lock_guard<std::mutex> lock(mu_);
    (tail_ != nullptr ? tail_->link : head_) = job;
    tail_ = job;
  }
  if (chunks - 1 >= static_cast<int64_t>(workers_.size())) {
    work_cv_.notify_all();
  } else {
    for (int64_t i = 0; i < chunks - 1; ++i) work_cv_.notify_one();
  }
  Work(job);
  std::unique_lock<std::mutex> lock(mu_);
  Unlink(job);  // no new worker can enter it
  done_cv_.wait(lock, [job] { return job->refs == 0; });
}

void ThreadPool::WorkerLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    work_cv_.wait(lock, [this] { return stop_ || head_ != nullptr; });
    if (stop_) return;
    Job* job = head_;
    if (job->next.load(std::memory_order_relaxed) >= job->n) {
      Unlink(job);  // exhausted; its caller finishes it
      continue;
    }
    ++job->refs;
    lock.unlock();
    Work(job);
    lock.lock();
    if (--job->refs == 0) done_cv_.notify_all();
  }
}

}  // namespace scn::internal
