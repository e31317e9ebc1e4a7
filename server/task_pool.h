// A small bounded thread pool for work that must not run on a gRPC reactor
// thread and is not batched (cloud uploads and their encoding). Its queue is
// core/common's BoundedQueue: TrySubmit never blocks a reactor.
#pragma once

#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "core/common/bounded_queue.h"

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
  std::mutex stop_mu_;
  BoundedQueue<std::function<void()>> tasks_;
  std::vector<std::thread> threads_;
};

}  // namespace scn::service
