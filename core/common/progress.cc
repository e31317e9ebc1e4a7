#include "core/common/progress.h"

#include <unistd.h>

#include <cstdio>

namespace scn {
namespace {

std::string FormatSeconds(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const int total = static_cast<int>(s + 0.5);
  char buf[32];
  if (total >= 3600) {
    std::snprintf(buf, sizeof(buf), "%d:%02d:%02d", total / 3600, (total / 60) % 60, total % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%02d:%02d", total / 60, total % 60);
  }
  return buf;
}

}  // namespace

ProgressBar::ProgressBar(int64_t total, std::string label, bool enabled)
    : total_(total > 0 ? total : 1),
      label_(std::move(label)),
      enabled_(enabled),
      tty_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Advance(int64_t n) {
  done_.fetch_add(n, std::memory_order_relaxed);
  Draw(false);
}

void ProgressBar::SetSuffix(const std::string& suffix) {
  std::lock_guard<std::mutex> lock(mu_);
  suffix_ = suffix;
}

void ProgressBar::Finish() {
  if (finished_) return;
  Draw(true);
  finished_ = true;
  if (enabled_ && tty_) std::fprintf(stderr, "\n");
}

void ProgressBar::Draw(bool force) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const int64_t done = done_.load(std::memory_order_relaxed);
  const double frac = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
  const int percent = static_cast<int>(frac * 100.0);
  if (tty_) {
    if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  } else {
    if (!force && percent / 5 == last_percent_logged_ / 5) return;
    // Finish() after a last Advance() that already logged this count.
    if (force && done == last_done_logged_) return;
    last_percent_logged_ = percent;
    last_done_logged_ = done;
  }
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - done) / rate : -1.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(frac * kWidth);
  std::string bar(filled, '#');
  bar.append(kWidth - filled, '.');
  std::fprintf(stderr, "%s%s [%s] %3d%% %lld/%lld %.1f/s elapsed %s eta %s %s%s",
               tty_ ? "\r" : "", label_.c_str(), bar.c_str(), percent,
               static_cast<long long>(done), static_cast<long long>(total_), rate,
               FormatSeconds(elapsed).c_str(), FormatSeconds(eta).c_str(), suffix_.c_str(),
               tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

}  // namespace scn
