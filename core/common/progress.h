// A terminal progress bar with rate and ETA for long jobs (generation,
// training, benchmarks). Thread-safe: workers call Advance() concurrently.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace scn {

class ProgressBar {
 public:
  // `total` units of work; `label` is printed before the bar. Output goes to
  // stderr; when stderr is not a terminal, a line is printed every ~5%.
  ProgressBar(int64_t total, std::string label, bool enabled = true);
  ~ProgressBar();

  void Advance(int64_t n = 1);
  // Extra text shown after the bar (for example the current loss).
  void SetSuffix(const std::string& suffix);
  void Finish();

 private:
  void Draw(bool force);

  const int64_t total_;
  const std::string label_;
  const bool enabled_;
  const bool tty_;
  std::atomic<int64_t> done_{0};
  std::mutex mu_;
  std::string suffix_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  int last_percent_logged_ = -1;
  int64_t last_done_logged_ = -1;  // non-TTY: the count of the last line written
  bool finished_ = false;
};

}  // namespace scn
