// The dynamic batcher: a bounded queue of query jobs and a pool of worker
// threads. Jobs with the same key (checker, scene, object) waiting at the
// same time are merged into one engine call of at most max_batch_rows rows
// (a single larger job runs alone). Work-conserving: when every worker is
// idle a job runs at once (an unloaded server adds no batching delay);
// while some worker is busy, a group waits until it is full or its first
// job has waited max_delay_us (oldest group first, so nothing starves).
// Cancelled jobs and jobs past their deadline complete without work.
//
// Thread-safety: Submit may be called from any thread; executors run on the
// worker threads, never on the caller's.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "absl/status/status.h"
#include "server/query_job.h"

namespace scn::service {

struct BatcherOptions {
  int workers = 2;
  int64_t max_batch_rows = 4096;
  int64_t max_delay_us = 200;
  int64_t max_queued_jobs = 4096;
  int64_t max_queued_rows = int64_t{1} << 23;
  // Wait up to max_delay_us even when every worker is idle.
  bool wait_when_idle = false;
};

class Batcher {
 public:
  // Runs a group of jobs with one key; must Complete every job (the batcher
  // completes any it leaves, and all of them if it throws, with Internal).
  using Executor = std::function<void(std::vector<QueryJob>* jobs)>;

  Batcher(const BatcherOptions& options, Executor executor);
  ~Batcher();

  // Queues a job (its `enqueued` is set here). ResourceExhausted when the
  // queue is full, Unavailable after Stop; `done` is then not called.
  absl::Status Submit(QueryJob&& job);

  // Refuses new jobs, runs everything queued, joins the workers.
  void Stop();

  int64_t queued_jobs() const;
  int64_t queued_rows() const;
  const BatcherOptions& options() const { return options_; }

 private:
  struct Group {
    std::string key;
    std::list<QueryJob> jobs;
    int64_t rows = 0;
  };
  void WorkerLoop();
  void Run(std::vector<QueryJob>* jobs);

  const BatcherOptions options_;
  const Executor executor_;
  std::mutex stop_mu_;  // serialises Stop
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::list<Group> groups_;  // by age of their oldest job
  std::unordered_map<std::string, std::list<Group>::iterator> by_key_;
  int64_t queued_jobs_ = 0;
  int64_t queued_rows_ = 0;
  int busy_ = 0;  // workers running a batch
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace scn::service
