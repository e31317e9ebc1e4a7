// Elapsed-time helpers. Wall time comes from the steady clock (never jumps
// with the system clock, so a measured interval is never negative). CPU time
// is what a thread or the process actually ran: on a shared machine the wall
// time of a step includes time slices lost to other jobs, its CPU time does
// not, so benchmarks report both.
#pragma once

#include <time.h>

#include <chrono>

namespace scn {

using SteadyClock = std::chrono::steady_clock;

// Seconds from `a` to `b`.
inline double SecondsBetween(SteadyClock::time_point a, SteadyClock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Seconds from `t0` to now.
inline double SecondsSince(SteadyClock::time_point t0) {
  return SecondsBetween(t0, SteadyClock::now());
}

// Wall time since construction or the last Restart().
class Stopwatch {
 public:
  Stopwatch() : start_(SteadyClock::now()) {}
  void Restart() { start_ = SteadyClock::now(); }
  double ElapsedSeconds() const { return SecondsSince(start_); }
  double ElapsedMs() const { return 1e3 * ElapsedSeconds(); }
  // Seconds since the last lap (or construction), restarting at the same
  // instant, so consecutive laps add up to the whole span.
  double LapSeconds() {
    const SteadyClock::time_point now = SteadyClock::now();
    const double s = SecondsBetween(start_, now);
    start_ = now;
    return s;
  }
  SteadyClock::time_point start() const { return start_; }

 private:
  SteadyClock::time_point start_;
};

// CPU seconds the calling thread has run (CLOCK_THREAD_CPUTIME_ID).
inline double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// CPU seconds all threads of this process have run (CLOCK_PROCESS_CPUTIME_ID).
inline double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The calling thread's CPU time since construction or the last Restart().
// Read it on the thread that constructed it.
class ThreadCpuStopwatch {
 public:
  ThreadCpuStopwatch() : start_(ThreadCpuSeconds()) {}
  void Restart() { start_ = ThreadCpuSeconds(); }
  double ElapsedSeconds() const { return ThreadCpuSeconds() - start_; }
  double ElapsedMs() const { return 1e3 * ElapsedSeconds(); }

 private:
  double start_;
};

}  // namespace scn
