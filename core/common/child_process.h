// A program run as a child process by a tool or test that orchestrates
// processes (scn_bench_rearrange starts scn_server, scn_sim_driver and
// scn_planner; the end-to-end tests start those and nginx): stdout and
// stderr into a log file, the ports read from the port file the program
// writes, SIGTERM then SIGKILL on the way out. The one spawner of the
// project: every tool and test that starts a process uses it.
//
// Contract:
//   - Start forks and execs args[0] (a path; no PATH search) with args[1...].
//     Nothing but async-signal-safe calls runs between fork and exec, so
//     the parent may have threads (gRPC clients do).
//   - Output: the child's stdout and stderr go to `log_path` (created or
//     truncated, opened before the fork); stdin and every descriptor the
//     parent opened without close-on-exec are inherited.
//   - Signals: the child starts with no signal blocked and every signal at
//     its default action, as from a shell, whatever the parent blocks (a
//     sigwait thread) or ignores. It stays in the parent's process group, so
//     a terminal's Ctrl-C reaches it too.
//   - Parent death: the child gets SIGTERM when the thread that started it
//     ends, which covers the parent dying by any means (SIGKILL, a crash, a
//     test's timeout) without running the destructor (Linux
//     PR_SET_PDEATHSIG). Start children from a thread that outlives them:
//     main(), or a test's body.
//   - Exit status: Wait, Running and Terminate reap the child; its code is
//     the exit status, or 128 + the signal's number when a signal ended it
//     (as a shell reports it).
//   - Timeouts: Start waits up to `port_timeout` for the port file; Wait up
//     to its `timeout`; Terminate up to `grace` between SIGTERM and SIGKILL.
//     The destructor is Terminate(): a child still running is stopped and
//     reaped before the object goes, so no child outlives its owner.
//
// Not thread-safe: one thread owns a ChildProcess.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace scn {

class ChildProcess {
 public:
  // Starts args[0] with args[1...], output into `log_path`. When `port_file`
  // is given (removed first, so a stale one is never read), waits up to
  // `port_timeout` for the child to write it: lines "NAME=PORT", at least
  // "grpc=PORT" (written atomically, as scn_server and scn_sim_driver do).
  // InvalidArgument with no program or when the log cannot be opened;
  // NotFound when args[0] is not executable; Unavailable, with the log's
  // tail, when the child exits before writing the port file or the time
  // runs out (the child is then stopped).
  static absl::StatusOr<std::unique_ptr<ChildProcess>> Start(
      std::vector<std::string> args, const std::string& log_path,
      const std::string& port_file = "",
      std::chrono::milliseconds port_timeout = std::chrono::seconds(120));
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();  // Terminate()

  // A port from the port file ("grpc", "metrics", ...); 0 when it named none
  // or there was no port file.
  int port(absl::string_view name = "grpc") const;
  std::string target() const { return "127.0.0.1:" + std::to_string(port()); }

  // True while the child runs; reaps it once it has exited.
  bool Running();
  // Sends `sig` (kill(2)); nothing once the child is reaped, so a recycled
  // pid is never signalled.
  void Signal(int sig);
  // The exit code; DeadlineExceeded after `timeout`, the child still running.
  absl::StatusOr<int> Wait(std::chrono::milliseconds timeout);
  // SIGTERM, up to `grace` for the exit, then SIGKILL; reaps. Idempotent.
  void Terminate(std::chrono::milliseconds grace = std::chrono::seconds(5));
  // SIGKILL now (no chance to drain or clean up), then reaps. Idempotent.
  void Kill();

  const std::string& log_path() const { return log_path_; }
  std::string LogTail(size_t bytes = 2000) const;

 private:
  ChildProcess() = default;
  bool Reap(int* code);  // true once the child has exited
  pid_t pid_ = -1;
  int code_ = -1;
  std::map<std::string, int, std::less<>> ports_;
  std::string log_path_;
};

}  // namespace scn
