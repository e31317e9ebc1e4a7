#include "client/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"

namespace scn::client {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

absl::StatusOr<std::unique_ptr<ChildProcess>> ChildProcess::Start(
    std::vector<std::string> args, const std::string& log_path, const std::string& port_file,
    std::chrono::milliseconds port_timeout) {
  if (args.empty()) return absl::InvalidArgumentError("ChildProcess: no program");
  if (::access(args[0].c_str(), X_OK) != 0) {
    return absl::NotFoundError(absl::StrCat("ChildProcess: ", args[0], " is not executable"));
  }
  if (!port_file.empty()) ::unlink(port_file.c_str());  // a stale one would be read as ours
  std::unique_ptr<ChildProcess> child(new ChildProcess());
  child->log_path_ = log_path;
  // Everything the child needs is prepared before fork: after it, only
  // async-signal-safe calls.
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return absl::InternalError("ChildProcess: fork failed");
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  child->pid_ = pid;
  if (port_file.empty()) return child;
  const auto deadline = Clock::now() + port_timeout;
  while (Clock::now() < deadline) {
    std::ifstream in(port_file);
    std::string line;
    if (std::getline(in, line) && line.rfind("grpc=", 0) == 0) {
      child->port_ = std::atoi(line.c_str() + 5);
      if (child->port_ > 0) return child;
    }
    int code = 0;
    if (child->Reap(&code)) {
      return absl::UnavailableError(absl::StrCat(args[0], " exited with ", code,
                                                 " before listening:\n", child->LogTail()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return absl::UnavailableError(
      absl::StrCat(args[0], " wrote no port file in time:\n", child->LogTail()));
}

ChildProcess::~ChildProcess() { Terminate(); }

bool ChildProcess::Reap(int* code) {
  if (pid_ <= 0) {
    *code = code_;
    return true;
  }
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) != pid_) return false;
  pid_ = -1;
  code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  *code = code_;
  return true;
}

absl::StatusOr<int> ChildProcess::Wait(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  int code = 0;
  while (!Reap(&code)) {
    if (Clock::now() >= deadline) {
      return absl::DeadlineExceededError(
          absl::StrCat("child still running after ", timeout.count(), " ms"));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return code;
}

void ChildProcess::Terminate(std::chrono::milliseconds grace) {
  int code = 0;
  if (Reap(&code)) return;
  ::kill(pid_, SIGTERM);
  if (Wait(grace).ok()) return;
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
  pid_ = -1;
  code_ = 128 + SIGKILL;
}

std::string ChildProcess::LogTail(size_t bytes) const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string all = ss.str();
  return all.size() > bytes ? all.substr(all.size() - bytes) : all;
}

}  // namespace scn::client
