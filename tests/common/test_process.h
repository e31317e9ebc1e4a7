// A process of a test that starts processes (core/common/child_process.h):
// output in DIR/NAME.log, the port from a port file ("grpc=PORT") when one
// is given, SIGKILL when the object goes. One copy for the planner's
// end-to-end and the fault-injection tests.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/common/child_process.h"
#include "tests/common/test_files.h"

namespace scn::testing {

class TestProcess {
 public:
  TestProcess(const std::string& dir, const std::string& name, std::vector<std::string> args,
              const std::string& port_file = "")
      : log_(dir + "/" + name + ".log") {
    auto started = ChildProcess::Start(std::move(args), log_, port_file, std::chrono::seconds(60));
    if (started.ok()) child_ = std::move(*started);
  }
  ~TestProcess() {
    if (child_) child_->Kill();
  }
  bool Exited() { return !child_ || !child_->Running(); }
  // Waits for the exit; -1 (and a kill) after `timeout`.
  int Wait(std::chrono::seconds timeout) {
    if (!child_) return -1;
    const absl::StatusOr<int> code = child_->Wait(timeout);
    if (!code.ok()) child_->Kill();
    return code.value_or(-1);
  }
  void Signal(int sig) {
    if (child_) child_->Signal(sig);
  }
  void Kill() {
    if (child_) child_->Kill();
  }
  // Until the log holds `text`, the process exits or `timeout` passes.
  bool WaitForLog(const std::string& text, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (log().find(text) != std::string::npos) return true;
      if (Exited()) return log().find(text) != std::string::npos;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  int port() const { return child_ ? child_->port() : 0; }
  std::string target() const { return child_ ? child_->target() : ""; }
  bool listening() const { return child_ && child_->port() > 0; }
  std::string log() const { return ReadFileOrEmpty(log_); }

 private:
  std::string log_;
  std::unique_ptr<ChildProcess> child_;  // one owner kills the child
};

}  // namespace scn::testing
