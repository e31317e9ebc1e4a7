// The one bounded blocking queue of the code base: many producers, many
// consumers, FIFO, a fixed capacity held in a ring allocated once (pushing
// and popping allocate nothing of their own), and Close():
//  - Push blocks while the queue is full and returns false once the queue is
//    closed (the value is dropped); TryPush never blocks and returns false
//    when full or closed (the value is left untouched);
//  - Pop blocks while the queue is empty and open, and returns std::nullopt
//    once it is closed and drained: items pushed before Close are still
//    handed out, so consumers finish the work already queued;
//  - PopFor is Pop with a time limit (std::nullopt also on timeout), TryPop
//    never blocks.
// Why one: the server's upload task pool and the trainer's batch prefetch
// each had their own deque, condition variables and stop flag.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace scn {

template <typename T>
class BoundedQueue {
 public:
  // capacity >= 1 (0 is taken as 1).
  explicit BoundedQueue(size_t capacity) : ring_(capacity > 0 ? capacity : 1) {}
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  bool Push(T value) {
    std::unique_lock<std::mutex> lock(mu_);
    not_full_.wait(lock, [this] { return closed_ || size_ < ring_.size(); });
    if (closed_) return false;
    Put(std::move(value));
    lock.unlock();
    not_empty_.notify_one();
    return true;
  }

  bool TryPush(T&& value) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (closed_ || size_ == ring_.size()) return false;
      Put(std::move(value));
    }
    not_empty_.notify_one();
    return true;
  }

  std::optional<T> Pop() {
    std::unique_lock<std::mutex> lock(mu_);
    not_empty_.wait(lock, [this] { return closed_ || size_ > 0; });
    return TakeAndNotify(lock);
  }

  template <typename Rep, typename Period>
  std::optional<T> PopFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    not_empty_.wait_for(lock, timeout, [this] { return closed_ || size_ > 0; });
    return TakeAndNotify(lock);
  }

  std::optional<T> TryPop() {
    std::unique_lock<std::mutex> lock(mu_);
    return TakeAndNotify(lock);
  }

  // Refuses further pushes and wakes every waiter; idempotent.
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      closed_ = true;
    }
    not_full_.notify_all();
    not_empty_.notify_all();
  }

  bool closed() const {
    std::lock_guard<std::mutex> lock(mu_);
    return closed_;
  }
  size_t size() const {
    std::lock_guard<std::mutex> lock(mu_);
    return size_;
  }
  size_t capacity() const { return ring_.size(); }

 private:
  void Put(T&& value) {  // mu_ held, not full
    ring_[(head_ + size_) % ring_.size()].emplace(std::move(value));
    ++size_;
  }

  // mu_ held through `lock`: the front item (std::nullopt when empty), and a
  // blocked producer woken for the freed slot.
  std::optional<T> TakeAndNotify(std::unique_lock<std::mutex>& lock) {
    if (size_ == 0) return std::nullopt;
    std::optional<T> out(std::move(*ring_[head_]));
    ring_[head_].reset();
    head_ = (head_ + 1) % ring_.size();
    --size_;
    lock.unlock();
    not_full_.notify_one();
    return out;
  }

  mutable std::mutex mu_;
  std::condition_variable not_full_;
  std::condition_variable not_empty_;
  std::vector<std::optional<T>> ring_;
  size_t head_ = 0;
  size_t size_ = 0;
  bool closed_ = false;
};

}  // namespace scn
