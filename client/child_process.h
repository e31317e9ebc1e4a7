// A project binary run as a child process by an orchestrating tool (the
// rearrangement benchmark starts scn_server, scn_sim_driver and
// scn_planner): stdout and stderr into a log file, the gRPC port read from
// the port file the binary writes ("grpc=PORT" on its first line), SIGTERM
// then SIGKILL on the way out.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace scn::client {

class ChildProcess {
 public:
  // Starts args[0] (a path) with args[1...]. When `port_file` is given, waits
  // up to `port_timeout` for the child to write it; Unavailable (with the
  // log's tail) if the child exits first or the time runs out.
  static absl::StatusOr<std::unique_ptr<ChildProcess>> Start(
      std::vector<std::string> args, const std::string& log_path,
      const std::string& port_file = "",
      std::chrono::milliseconds port_timeout = std::chrono::seconds(120));
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();  // Terminate()

  int port() const { return port_; }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  // The exit code (128 + signal when killed by one); DeadlineExceeded after
  // `timeout`, the child still running.
  absl::StatusOr<int> Wait(std::chrono::milliseconds timeout);
  // SIGTERM, up to `grace` for the exit, then SIGKILL. Idempotent.
  void Terminate(std::chrono::milliseconds grace = std::chrono::seconds(5));
  const std::string& log_path() const { return log_path_; }
  std::string LogTail(size_t bytes = 2000) const;

 private:
  ChildProcess() = default;
  bool Reap(int* code);  // true once the child has exited
  pid_t pid_ = -1;
  int port_ = 0;
  int code_ = -1;
  std::string log_path_;
};

}  // namespace scn::client
