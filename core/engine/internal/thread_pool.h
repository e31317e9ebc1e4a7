// Internal to core/engine: a small persistent thread pool for fork-join
// loops. The calling thread always takes part, so ParallelFor never waits on
// a pool busy with another caller's work: concurrent callers share the
// workers and each finishes its own loop. No allocation per call.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace scn::internal {

class ThreadPool {
 public:
  // `threads` counts the caller: threads - 1 workers are started.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls fn(begin, end) on disjoint chunks of at most `grain` items
  // covering [0, n), on the workers and the calling thread; returns when all
  // chunks are done. fn must not throw.
  template <typename Fn>
  void ParallelFor(int64_t n, int64_t grain, const Fn& fn) {
    if (n <= 0) return;
    if (grain < 1) grain = 1;
    if (workers_.empty() || n <= grain) {
      fn(int64_t{0}, n);
      return;
    }
    Job job;
    job.n = n;
    job.grain = grain;
    job.ctx = &fn;
    job.call = [](const void* ctx, int64_t b, int64_t e) { (*static_cast<const Fn*>(ctx))(b, e); };
    Run(&job);
  }

 private:
  struct Job {
    int64_t n = 0, grain = 1;
    const void* ctx = nullptr;
    void (*call)(const void*, int64_t, int64_t) = nullptr;
    std::atomic<int64_t> next{0};
    int refs = 0;         // workers inside the job, guarded by mu_
    Job* link = nullptr;  // intrusive queue, guarded by mu_
  };
  void Run(Job* job);
  static void Work(Job* job);
  void WorkerLoop();
  void Unlink(Job* job);  // mu_ held

  std::mutex mu_;
  std::condition_variable work_cv_;  // workers wait for jobs
  std::condition_variable done_cv_;  // callers wait for refs == 0
  Job* head_ = nullptr;
  Job* tail_ = nullptr;
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace scn::internal
