#include "server/batcher.h"

#include <exception>

#include "absl/strings/str_format.h"

namespace scn::service {

Batcher::Batcher(const BatcherOptions& options, Executor executor)
    : options_(options), executor_(std::move(executor)) {
  const int n = options_.workers > 0 ? options_.workers : 1;
  workers_.reserve(n);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

Batcher::~Batcher() { Stop(); }

absl::Status Batcher::Submit(QueryJob&& job) {
  job.enqueued = Clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return absl::UnavailableError("the server is shutting down");
    if (queued_jobs_ >= options_.max_queued_jobs)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the query queue is full (%d requests waiting); retry later or add servers",
          queued_jobs_));
    // A job larger than the row budget is admitted only into an empty queue.
    if (queued_rows_ > 0 && queued_rows_ + job.rows > options_.max_queued_rows)
      return absl::ResourceExhaustedError(
          absl::StrFormat("the query queue is full (%d pose rows waiting, limit %d); retry later",
                          queued_rows_, options_.max_queued_rows));
    auto it = by_key_.find(job.key);
    if (it == by_key_.end()) {
      groups_.push_back(Group{job.key, {}, 0});
      it = by_key_.emplace(job.key, std::prev(groups_.end())).first;
    }
    Group& g = *it->second;
    g.rows += job.rows;
    queued_rows_ += job.rows;
    ++queued_jobs_;
    g.jobs.push_back(std::move(job));
  }
  cv_.notify_one();
  return absl::OkStatus();
}

void Batcher::WorkerLoop() {
  const auto max_delay = std::chrono::microseconds(options_.max_delay_us);
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    if (groups_.empty()) {
      if (stopping_) return;
      cv_.wait(lock);
      continue;
    }
    // The oldest group once it is due (so nothing starves), else any full
    // one; anything at once when no worker is busy.
    auto it = groups_.begin();
    const Clock::time_point due = it->jobs.front().enqueued + max_delay;
    const Clock::time_point now = Clock::now();
    const bool may_wait = busy_ > 0 || options_.wait_when_idle;
    if (!stopping_ && may_wait && now < due && it->rows < options_.max_batch_rows) {
      auto full = std::next(it);
      while (full != groups_.end() && full->rows < options_.max_batch_rows) ++full;
      if (full == groups_.end()) {
        cv_.wait_until(lock, due);
        continue;
      }
      it = full;
    }
    std::vector<QueryJob> batch;
    int64_t rows = 0;
    while (!it->jobs.empty() &&
           (batch.empty() || rows + it->jobs.front().rows <= options_.max_batch_rows)) {
      rows += it->jobs.front().rows;
      batch.push_back(std::move(it->jobs.front()));
      it->jobs.pop_front();
    }
    it->rows -= rows;
    queued_rows_ -= rows;
    queued_jobs_ -= static_cast<int64_t>(batch.size());
    if (it->jobs.empty()) {
      by_key_.erase(it->key);
      groups_.erase(it);
    } else {
      cv_.notify_one();  // the rest of this group may be ready for another worker
    }
    ++busy_;
    lock.unlock();
    Run(&batch);
    lock.lock();
    --busy_;
    if (!groups_.empty()) cv_.notify_one();  // a waiting group may go now
  }
}

void Batcher::Run(std::vector<QueryJob>* batch) {
  const Clock::time_point now = Clock::now();
  std::vector<QueryJob> live;
  live.reserve(batch->size());
  for (QueryJob& job : *batch) {
    if (job.cancelled && job.cancelled->load(std::memory_order_relaxed)) {
      job.Complete(absl::CancelledError("the request was cancelled before it ran"), {});
    } else if (now > job.deadline) {
      const double waited_ms =
          std::chrono::duration<double, std::milli>(now - job.enqueued).count();
      job.Complete(
          absl::DeadlineExceededError(absl::StrFormat(
              "the deadline passed after %.2f ms in the queue, before the query ran", waited_ms)),
          {});
    } else {
      live.push_back(std::move(job));
    }
  }
  if (live.empty()) return;
  absl::Status failure = absl::InternalError("the executor left the request unanswered");
  try {
    executor_(&live);
  } catch (const std::exception& e) {
    failure = absl::InternalError(absl::StrFormat("query failed: %s", e.what()));
  } catch (...) {
    failure = absl::InternalError("query failed with an unknown exception");
  }
  for (QueryJob& job : live)
    if (job.done) job.Complete(failure, {});
}

void Batcher::Stop() {
  std::lock_guard<std::mutex> stop_lock(stop_mu_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
}

int64_t Batcher::queued_jobs() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queued_jobs_;
}

int64_t Batcher::queued_rows() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queued_rows_;
}

}  // namespace scn::service
