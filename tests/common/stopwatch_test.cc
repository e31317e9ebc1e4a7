#include "core/common/stopwatch.h"

#include <gtest/gtest.h>

#include <thread>

namespace scn {
namespace {

// Only lower bounds: a sleep lasts at least as long as asked, and a busy
// loop costs CPU time; upper bounds would depend on the machine's load.
TEST(StopwatchTest, MeasuresAtLeastTheTimeSlept) {
  Stopwatch sw;
  const auto t0 = SteadyClock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GE(sw.ElapsedSeconds(), 0.020);
  EXPECT_GE(sw.ElapsedMs(), 20.0);
  EXPECT_GE(SecondsSince(t0), 0.020);
  EXPECT_GE(SecondsBetween(sw.start(), t0), 0.0);
  sw.Restart();
  EXPECT_LT(sw.ElapsedSeconds(), SecondsSince(t0));
}

TEST(StopwatchTest, ThreadCpuTimeGrowsWithWorkNotWithSleep) {
  ThreadCpuStopwatch cpu;
  const double process0 = ProcessCpuSeconds();
  volatile double sink = 0;
  const Stopwatch wall;
  while (wall.ElapsedSeconds() < 0.05) {
    for (int i = 0; i < 1000; ++i) sink = sink + 1e-9 * i;
  }
  EXPECT_GT(cpu.ElapsedSeconds(), 0.0);
  EXPECT_GT(ProcessCpuSeconds(), process0);
  cpu.Restart();
  const double before = cpu.ElapsedMs();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // Sleeping costs (almost) no CPU: far less than the 50 ms slept.
  EXPECT_LT(cpu.ElapsedMs() - before, 25.0);
}

}  // namespace
}  // namespace scn
