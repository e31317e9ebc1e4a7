#include "server/task_pool.h"

#include <algorithm>

namespace scn::service {

TaskPool::TaskPool(int threads, int max_queued)
    : tasks_(static_cast<size_t>(std::max(1, max_queued))) {
  const int n = threads > 0 ? threads : 1;
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { Loop(); });
}

TaskPool::~TaskPool() { Stop(); }

bool TaskPool::TrySubmit(std::function<void()> task) { return tasks_.TryPush(std::move(task)); }

void TaskPool::Loop() {
  // Pop hands out what was queued before Stop, then std::nullopt.
  while (auto task = tasks_.Pop()) (*task)();  // tasks catch their own exceptions (service.cc)
}

void TaskPool::Stop() {
  std::lock_guard<std::mutex> stop_lock(stop_mu_);
  tasks_.Close();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

int TaskPool::queued() const { return static_cast<int>(tasks_.size()); }

}  // namespace scn::service
