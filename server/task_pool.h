// A small bounded thread pool for work that must not run on a gRPC reactor
// thread and is not batched (cloud uploads and their encoding).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace scn::service {

class TaskPool {
 public:
  TaskPool(int threads, int max_queued);
  ~TaskPool();
  // False when the queue is full or the pool is stopped (the task is dropped).
  bool TrySubmit(std::function<void()> task);
  // Runs what is queued, then joins.
  void Stop();
  int queued() const;

 private:
  void Loop();
  const int max_queued_;
  std::mutex stop_mu_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace scn::service
