#include "core/common/progress.h"

#include <gtest/gtest.h>

#include <string>

namespace scn {
namespace {

int CountLines(const std::string& s, const std::string& needle) {
  int n = 0;
  for (size_t at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
  return n;
}

// Tests run with stderr not a terminal: the bar logs one line per 5% and
// the final line once, even when Finish() follows the last Advance().
TEST(ProgressBarTest, LogsEachStepOnceWhenNotATerminal) {
  testing::internal::CaptureStderr();
  {
    ProgressBar bar(20, "work");
    for (int i = 0; i < 20; ++i) bar.Advance();
    bar.Finish();
    bar.Finish();
  }
  const std::string out = testing::internal::GetCapturedStderr();
  EXPECT_EQ(CountLines(out, " 20/20 "), 1) << out;
  EXPECT_EQ(CountLines(out, "\n"), 20) << out;  // 5%, 10%, ... 100%
  EXPECT_EQ(out.find('\r'), std::string::npos);
}

TEST(ProgressBarTest, DisabledBarPrintsNothing) {
  testing::internal::CaptureStderr();
  {
    ProgressBar bar(10, "quiet", /*enabled=*/false);
    bar.Advance(10);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace scn
