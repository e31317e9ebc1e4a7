#include "core/common/child_process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/common/test_files.h"

namespace scn {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string MakeTempDir() { return testing::MakeTempDir("scn_child_process"); }

// A shell command as a child; $0 in the command is `arg`.
absl::StatusOr<std::unique_ptr<ChildProcess>> Shell(const std::string& command,
                                                    const std::string& log,
                                                    const std::string& arg = "sh",
                                                    const std::string& port_file = "",
                                                    std::chrono::milliseconds timeout = 10s) {
  return ChildProcess::Start({"/bin/sh", "-c", command, arg}, log, port_file, timeout);
}

// Writes "grpc=$$" atomically to $0, the shell's pid as a port, then sleeps.
constexpr char kWritePidAndSleep[] =
    "printf 'grpc=%d\\nmetrics=7\\n' $$ > \"$0.tmp\" && mv \"$0.tmp\" \"$0\"; exec sleep 30";

bool Alive(pid_t pid) { return ::kill(pid, 0) == 0 || errno != ESRCH; }

TEST(ChildProcess, ExitCodeAndLogCapture) {
  const std::string dir = MakeTempDir();
  auto child = Shell("echo out; echo err >&2; exit 3", dir + "/log");
  ASSERT_TRUE(child.ok()) << child.status();
  auto code = (*child)->Wait(10s);
  ASSERT_TRUE(code.ok()) << code.status();
  EXPECT_EQ(*code, 3);
  EXPECT_FALSE((*child)->Running());
  EXPECT_EQ((*child)->LogTail(), "out\nerr\n");
  EXPECT_EQ((*child)->LogTail(4), "err\n");
  EXPECT_EQ((*child)->log_path(), dir + "/log");
  EXPECT_EQ((*child)->port(), 0);  // no port file
  // Reaped: further waits, signals and stops keep the code and touch nothing.
  (*child)->Signal(SIGKILL);
  (*child)->Terminate();
  (*child)->Kill();
  EXPECT_EQ(*(*child)->Wait(0ms), 3);
}

TEST(ChildProcess, ASignalledChildReports128PlusTheSignal) {
  const std::string dir = MakeTempDir();
  auto child = ChildProcess::Start({"/bin/sleep", "30"}, dir + "/log");
  ASSERT_TRUE(child.ok()) << child.status();
  EXPECT_TRUE((*child)->Running());
  (*child)->Signal(SIGUSR1);
  auto code = (*child)->Wait(10s);
  ASSERT_TRUE(code.ok()) << code.status();
  EXPECT_EQ(*code, 128 + SIGUSR1);
}

TEST(ChildProcess, WaitTimesOutAndTerminateStopsTheChild) {
  const std::string dir = MakeTempDir();
  auto child = ChildProcess::Start({"/bin/sleep", "30"}, dir + "/log");
  ASSERT_TRUE(child.ok()) << child.status();
  const auto t0 = Clock::now();
  auto code = (*child)->Wait(100ms);
  EXPECT_EQ(code.status().code(), absl::StatusCode::kDeadlineExceeded) << code.status();
  EXPECT_GE(Clock::now() - t0, 100ms);
  EXPECT_TRUE((*child)->Running());
  (*child)->Terminate();
  EXPECT_FALSE((*child)->Running());
  EXPECT_EQ(*(*child)->Wait(0ms), 128 + SIGTERM);
}

TEST(ChildProcess, TerminateEscalatesToSigkillAfterTheGrace) {
  const std::string dir = MakeTempDir();
  auto child = Shell("trap '' TERM; echo ready; while :; do sleep 0.05; done", dir + "/log");
  ASSERT_TRUE(child.ok()) << child.status();
  const auto deadline = Clock::now() + 10s;
  while ((*child)->LogTail().find("ready") == std::string::npos && Clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ((*child)->LogTail(), "ready\n");
  const auto t0 = Clock::now();
  (*child)->Terminate(200ms);
  EXPECT_GE(Clock::now() - t0, 200ms);
  EXPECT_EQ(*(*child)->Wait(0ms), 128 + SIGKILL);
}

TEST(ChildProcess, KillEndsTheChildAtOnce) {
  const std::string dir = MakeTempDir();
  auto child = Shell("trap '' TERM; exec sleep 30", dir + "/log");
  ASSERT_TRUE(child.ok()) << child.status();
  (*child)->Kill();
  EXPECT_FALSE((*child)->Running());
  EXPECT_EQ(*(*child)->Wait(0ms), 128 + SIGKILL);
}

TEST(ChildProcess, ReadsEveryPortOfThePortFileAndIgnoresAStaleOne) {
  const std::string dir = MakeTempDir();
  const std::string port_file = dir + "/ports";
  std::ofstream(port_file) << "grpc=1\n";  // a previous run's
  auto child = Shell("sleep 0.2; printf 'grpc=4242\\nmetrics=4343\\n' > \"$0.tmp\" && "
                     "mv \"$0.tmp\" \"$0\"; exec sleep 30",
                     dir + "/log", port_file, port_file);
  ASSERT_TRUE(child.ok()) << child.status();
  EXPECT_EQ((*child)->port(), 4242);
  EXPECT_EQ((*child)->port("grpc"), 4242);
  EXPECT_EQ((*child)->port("metrics"), 4343);
  EXPECT_EQ((*child)->port("admin"), 0);
  EXPECT_EQ((*child)->target(), "127.0.0.1:4242");
  EXPECT_TRUE((*child)->Running());
}

TEST(ChildProcess, AChildThatExitsBeforeItsPortFileIsUnavailableWithItsLog) {
  const std::string dir = MakeTempDir();
  auto child = Shell("echo cannot bind; exit 4", dir + "/log", "sh", dir + "/ports");
  ASSERT_EQ(child.status().code(), absl::StatusCode::kUnavailable) << child.status();
  EXPECT_NE(child.status().message().find("exited with 4"), std::string::npos) << child.status();
  EXPECT_NE(child.status().message().find("cannot bind"), std::string::npos) << child.status();
}

TEST(ChildProcess, APortFileTimeoutStopsTheChild) {
  const std::string dir = MakeTempDir();
  const std::string pid_file = dir + "/pid";
  // The child writes its pid (in a file that is not the awaited port file).
  auto child = Shell(kWritePidAndSleep, dir + "/log", pid_file, dir + "/never", 2s);
  ASSERT_EQ(child.status().code(), absl::StatusCode::kUnavailable) << child.status();
  EXPECT_NE(child.status().message().find("wrote no port file in time"), std::string::npos);
  std::ifstream in(pid_file);
  std::string line;
  ASSERT_TRUE(std::getline(in, line)) << "the child never ran";
  const pid_t pid = std::stoi(line.substr(5));
  EXPECT_FALSE(Alive(pid));  // stopped and reaped
}

TEST(ChildProcess, TheDestructorStopsAndReapsTheChild) {
  const std::string dir = MakeTempDir();
  pid_t pid = 0;
  {
    auto child = Shell(kWritePidAndSleep, dir + "/log", dir + "/ports", dir + "/ports");
    ASSERT_TRUE(child.ok()) << child.status();
    pid = (*child)->port();
    EXPECT_EQ((*child)->port("metrics"), 7);
    ASSERT_TRUE(Alive(pid));
  }
  EXPECT_FALSE(Alive(pid));
}

TEST(ChildProcess, StartErrors) {
  const std::string dir = MakeTempDir();
  EXPECT_EQ(ChildProcess::Start({}, dir + "/log").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ChildProcess::Start({"/nonexistent/binary"}, dir + "/log").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(ChildProcess::Start({"/bin/true"}, dir + "/no/such/dir/log").status().code(),
            absl::StatusCode::kInvalidArgument);
}

// The parent blocks SIGTERM and ignores SIGINT (as a sigwait server does);
// the child starts with neither.
TEST(ChildProcess, TheChildStartsWithNoSignalBlockedOrIgnored) {
  const std::string dir = MakeTempDir();
  sigset_t term, old_mask;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, &term, &old_mask), 0);
  struct sigaction ignore = {}, old_int = {};
  ignore.sa_handler = SIG_IGN;
  ASSERT_EQ(::sigaction(SIGINT, &ignore, &old_int), 0);
  auto status = ChildProcess::Start({"/bin/grep", "-E", "^Sig(Blk|Ign)", "/proc/self/status"},
                                    dir + "/status");
  auto sleeper = ChildProcess::Start({"/bin/sleep", "30"}, dir + "/log");
  ::sigaction(SIGINT, &old_int, nullptr);
  ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  ASSERT_TRUE(status.ok()) << status.status();
  ASSERT_TRUE(sleeper.ok()) << sleeper.status();
  EXPECT_EQ(*(*status)->Wait(10s), 0);
  EXPECT_EQ((*status)->LogTail(), "SigBlk:\t0000000000000000\nSigIgn:\t0000000000000000\n");
  (*sleeper)->Signal(SIGINT);
  EXPECT_EQ(*(*sleeper)->Wait(10s), 128 + SIGINT);
}

// A parent that dies without its destructors (SIGKILL, a crash): the child
// gets SIGTERM. This test is the grandparent: as the subreaper it inherits
// the orphan and reads how it ended.
TEST(ChildProcess, TheChildGetsSigtermWhenItsParentDies) {
  const std::string dir = MakeTempDir();
  const std::string pid_file = dir + "/pid";
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  const pid_t parent = ::fork();
  ASSERT_GE(parent, 0);
  if (parent == 0) {
    auto child = Shell(kWritePidAndSleep, dir + "/log", pid_file, pid_file);
    ::_exit(child.ok() ? 0 : 1);  // no destructor: the child is left behind
  }
  int status = 0;
  ASSERT_EQ(::waitpid(parent, &status, 0), parent);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  std::ifstream in(pid_file);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const pid_t orphan = std::stoi(line.substr(5));
  const auto deadline = Clock::now() + 10s;
  pid_t reaped = 0;
  while ((reaped = ::waitpid(orphan, &status, WNOHANG)) == 0 && Clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
  ASSERT_EQ(reaped, orphan) << "the child outlived its parent";
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
}

}  // namespace
}  // namespace scn
