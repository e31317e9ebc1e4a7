// The one fork-join parallel-for of the code base, on a persistent pool.
//
// Why one: each site used to start its own threads per call with its own
// default thread count and its own idea of what an error does. Here
//  - the worker count is fixed when a pool is made (DefaultThreads() unless
//    the owner passes a count: its --threads flag);
//  - the calling thread always takes part, so a call never waits on a pool
//    busy with another caller's loop: concurrent callers share the workers
//    and each finishes its own loop;
//  - a call allocates nothing (the job lives on the caller's stack and the
//    body is called through a function pointer, not a std::function);
//  - [0, n) is handed out in chunks of at most `grain` indices, claimed in
//    increasing order from a shared counter (which thread runs which chunk
//    is not fixed: bodies must write per index, never depend on order);
//  - errors: a body may return absl::Status. The first non-OK status stops
//    the handing out of new chunks; chunks already running finish; the call
//    returns that status (with one thread: the lowest failing chunk's). A
//    body returning void cannot fail and the call returns void. Bodies must
//    not throw: catch at the body and return a Status;
//  - nesting: a ParallelFor on a pool from inside a body running on that same
//    pool runs inline on the calling thread, chunk by chunk (the outer loop
//    already keeps the workers busy). Another pool's loop nests normally.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"

namespace scn {

// std::thread::hardware_concurrency(), at least 1: the thread count a pool
// or a `threads` option of 0 means.
int DefaultThreads();
// `threads` when > 0, else DefaultThreads().
int ResolveThreads(int threads);

// A grain for n indices on `threads` threads (0: DefaultThreads()): about
// four chunks per thread, so uneven per-index costs still balance, and at
// least `min_grain` indices a chunk (to amortise a body's per-chunk setup).
int64_t GrainFor(int64_t n, int threads, int64_t min_grain = 1);

class ThreadPool {
 public:
  // `threads` counts the caller: threads - 1 workers start now. 0 means
  // DefaultThreads().
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // The process-wide pool the free ParallelFor below runs on. It starts with
  // DefaultThreads() and grows (once, never shrinks) when a call asks for
  // more; it lives until the process exits.
  static ThreadPool& Shared();

  int threads() const { return num_workers_.load(std::memory_order_acquire) + 1; }

  // Starts workers until threads() >= `threads` (allocates; not for hot
  // paths, a no-op once the pool is large enough).
  void Reserve(int threads);

  // Calls fn(begin, end) on disjoint chunks of at most `grain` indices that
  // cover [0, n), on at most `max_threads` threads (0: all of the pool's),
  // the caller among them; returns when every chunk handed out is done. fn
  // returns absl::Status (then so does this) or void (then this returns void).
  template <typename Fn>
  auto ParallelFor(int64_t n, int64_t grain, const Fn& fn, int max_threads = 0)
      -> std::conditional_t<std::is_void_v<std::invoke_result_t<const Fn&, int64_t, int64_t>>, void,
                            absl::Status> {
    using R = std::invoke_result_t<const Fn&, int64_t, int64_t>;
    static_assert(std::is_void_v<R> || std::is_same_v<R, absl::Status>,
                  "a ParallelFor body returns void or absl::Status");
    if (grain < 1) grain = 1;
    const int helpers =
        max_threads > 0 ? max_threads - 1 : num_workers_.load(std::memory_order_acquire);
    if (n <= grain || helpers <= 0 || num_workers_.load(std::memory_order_relaxed) == 0 ||
        current_pool_ == this) {
      return RunInline(n, grain, fn);
    }
    Job job;
    job.n = n;
    job.grain = grain;
    job.max_helpers = helpers;
    job.ctx = &fn;
    job.call = [](const void* ctx, int64_t b, int64_t e) -> absl::Status {
      if constexpr (std::is_void_v<R>) {
        (*static_cast<const Fn*>(ctx))(b, e);
        return absl::OkStatus();
      } else {
        return (*static_cast<const Fn*>(ctx))(b, e);
      }
    };
    Run(&job);
    if constexpr (!std::is_void_v<R>) return std::move(job.error);
  }

 private:
  struct Job {
    int64_t n = 0, grain = 1;
    int max_helpers = 0;  // workers allowed in the job besides the caller
    const void* ctx = nullptr;
    absl::Status (*call)(const void*, int64_t, int64_t) = nullptr;
    std::atomic<int64_t> next{0};
    std::atomic<bool> failed{false};
    absl::Status error;   // written once, by the thread that set `failed`
    int refs = 0;         // workers inside the job, guarded by mu_
    Job* link = nullptr;  // intrusive queue, guarded by mu_
  };

  // Marks the calling thread as running a body of `pool` for its lifetime.
  class BodyScope {
   public:
    explicit BodyScope(const ThreadPool* pool) : saved_(current_pool_) { current_pool_ = pool; }
    ~BodyScope() { current_pool_ = saved_; }
    BodyScope(const BodyScope&) = delete;
    BodyScope& operator=(const BodyScope&) = delete;

   private:
    const ThreadPool* saved_;
  };

  template <typename Fn>
  auto RunInline(int64_t n, int64_t grain, const Fn& fn)
      -> std::conditional_t<std::is_void_v<std::invoke_result_t<const Fn&, int64_t, int64_t>>, void,
                            absl::Status> {
    using R = std::invoke_result_t<const Fn&, int64_t, int64_t>;
    BodyScope scope(this);
    for (int64_t b = 0; b < n; b += grain) {
      const int64_t e = b + grain < n ? b + grain : n;
      if constexpr (std::is_void_v<R>) {
        fn(b, e);
      } else {
        absl::Status st = fn(b, e);
        if (!st.ok()) return st;
      }
    }
    if constexpr (!std::is_void_v<R>) return absl::OkStatus();
  }

  void Run(Job* job);
  void Work(Job* job);
  void WorkerLoop();
  Job* FindJob();         // mu_ held: the oldest job a worker may enter
  void Unlink(Job* job);  // mu_ held

  static thread_local const ThreadPool* current_pool_;

  std::mutex mu_;
  std::condition_variable work_cv_;  // workers wait for jobs
  std::condition_variable done_cv_;  // callers wait for refs == 0
  Job* head_ = nullptr;
  Job* tail_ = nullptr;
  bool stop_ = false;
  std::mutex grow_mu_;  // serialises Reserve and the destructor
  std::atomic<int> num_workers_{0};
  std::vector<std::thread> workers_;  // guarded by grow_mu_
};

// ThreadPool::Shared().ParallelFor on at most `threads` threads (0:
// DefaultThreads(); the shared pool grows to `threads` when it is smaller).
template <typename Fn>
auto ParallelFor(int64_t n, int64_t grain, int threads, const Fn& fn) {
  ThreadPool& pool = ThreadPool::Shared();
  const int t = ResolveThreads(threads);
  pool.Reserve(t);
  return pool.ParallelFor(n, grain, fn, t);
}

}  // namespace scn
