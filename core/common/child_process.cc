#include "core/common/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace scn {
namespace {

using Clock = std::chrono::steady_clock;

// The "NAME=PORT" lines of a port file; empty until it names a grpc port.
std::map<std::string, int, std::less<>> ReadPorts(const std::string& port_file) {
  std::ifstream in(port_file);
  std::map<std::string, int, std::less<>> ports;
  std::string line;
  while (std::getline(in, line)) {
    const std::pair<absl::string_view, absl::string_view> kv = absl::StrSplit(line, '=');
    int port = 0;
    if (absl::SimpleAtoi(kv.second, &port)) ports[std::string(kv.first)] = port;
  }
  const auto grpc = ports.find("grpc");
  if (grpc == ports.end() || grpc->second <= 0) ports.clear();
  return ports;
}

// In the child between fork and exec: async-signal-safe calls only.
[[noreturn]] void ExecChild(char* const* argv, int log_fd, pid_t parent) {
  ::dup2(log_fd, 1);  // the copies drop close-on-exec; log_fd itself closes at exec
  ::dup2(log_fd, 2);
  struct sigaction dfl = {};
  dfl.sa_handler = SIG_DFL;
  for (int sig = 1; sig < NSIG; ++sig) ::sigaction(sig, &dfl, nullptr);  // fails for KILL, STOP
  sigset_t none;
  ::sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) ::raise(SIGTERM);  // the parent died before prctl
  ::execv(argv[0], argv);
  ::_exit(127);
}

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
  const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("ChildProcess: cannot open the log ", log_path));
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) ExecChild(argv.data(), log_fd, parent);
  ::close(log_fd);
  if (pid < 0) return absl::InternalError("ChildProcess: fork failed");
  child->pid_ = pid;
  if (port_file.empty()) return child;
  const auto deadline = Clock::now() + port_timeout;
  while (Clock::now() < deadline) {
    child->ports_ = ReadPorts(port_file);
    if (!child->ports_.empty()) return child;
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

int ChildProcess::port(absl::string_view name) const {
  const auto it = ports_.find(name);
  return it == ports_.end() ? 0 : it->second;
}

bool ChildProcess::Reap(int* code) {
  if (pid_ <= 0) {
    *code = code_;
    return true;
  }
  int status = 0;
  const pid_t reaped = ::waitpid(pid_, &status, WNOHANG);
  if (reaped == 0 || (reaped < 0 && errno == EINTR)) return false;
  pid_ = -1;
  // ECHILD: reaped elsewhere (SIGCHLD ignored); gone, its code unknown.
  code_ = reaped < 0 ? -1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  *code = code_;
  return true;
}

bool ChildProcess::Running() {
  int code = 0;
  return !Reap(&code);
}

void ChildProcess::Signal(int sig) {
  if (pid_ > 0) ::kill(pid_, sig);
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
  Kill();
}

void ChildProcess::Kill() {
  int code = 0;
  if (Reap(&code)) return;
  ::kill(pid_, SIGKILL);
  while (!Reap(&code)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

std::string ChildProcess::LogTail(size_t bytes) const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string all = ss.str();
  return all.size() > bytes ? all.substr(all.size() - bytes) : all;
}

}  // namespace scn
