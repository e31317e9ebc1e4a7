// Child processes for the loopback scale-out test: scn_server replicas
// (ports picked by the server, read back from --port-file) and an nginx
// balancer run as the current user from a config rendered from
// deploy/nginx/scn-balancer.conf.in into a temporary prefix.
#pragma once

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/service/loopback.h"
#include "tests/common/spawn.h"

namespace scn::scaleout_testing {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string MakeTempDir(const std::string& stem) {
  std::string tmpl = "/tmp/" + stem + "_XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const char* d = ::mkdtemp(buf.data());
  return d ? std::string(d) : std::string("/tmp");
}

// A port on 127.0.0.1 that was free a moment ago (for nginx, which cannot
// report a port it picked itself).
inline int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0) {
    socklen_t len = sizeof(addr);
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
    port = ntohs(addr.sin_port);
  }
  ::close(fd);
  return port;
}

// True when something accepts TCP connections on 127.0.0.1:port.
inline bool Accepts(int port) {
  const int fd = service::testing::ConnectLoopback(port);
  if (fd >= 0) ::close(fd);
  return fd >= 0;
}

// fork + exec of args, stdout and stderr to log_path; killed (SIGKILL) on
// destruction unless it already exited.
class ChildProcess {
 public:
  ChildProcess(std::vector<std::string> args, const std::string& log_path) {
    pid_ = scn::testing::SpawnLogged(std::move(args), log_path);
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running() {
    if (pid_ <= 0) return false;
    int status;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return pid_ > 0;
  }
  void Signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  // Waits up to `timeout` for the exit; the exit code, or -1 on timeout.
  int Wait(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (running() && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
    return running() ? -1 : exit_code_;
  }

 private:
  pid_t pid_ = -1;
  int exit_code_ = -1;
};

// One scn_server replica with the point-distance checker on loopback.
class Replica {
 public:
  Replica(const std::string& name, std::vector<std::string> extra = {})
      : name_(name), dir_(MakeTempDir("scn_replica_" + name)) {
    const std::string port_file = dir_ + "/ports";
    std::vector<std::string> args = {SCN_SERVER_BIN,
                                     "--listen",
                                     "127.0.0.1:0",
                                     "--metrics-listen",
                                     "127.0.0.1:0",
                                     "--port-file",
                                     port_file,
                                     "--replica-name",
                                     name,
                                     "--workers",
                                     "1",
                                     "--checkers",
                                     "point-distance",
                                     "--no-robot"};
    args.insert(args.end(), extra.begin(), extra.end());
    process_ = std::make_unique<ChildProcess>(args, dir_ + "/server.log");
    const auto deadline = Clock::now() + 30s;
    while (Clock::now() < deadline && process_->running()) {
      const std::string ports = ReadFile(port_file);
      if (ports.find("metrics=") != std::string::npos) {
        std::sscanf(ports.c_str(), "grpc=%d\nmetrics=%d", &port_, &metrics_port_);
        break;
      }
      std::this_thread::sleep_for(20ms);
    }
  }
  bool ok() { return port_ > 0 && process_->running(); }
  const std::string& name() const { return name_; }
  int port() const { return port_; }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const { return ReadFile(dir_ + "/server.log"); }
  ChildProcess& process() { return *process_; }

 private:
  std::string name_, dir_;
  std::unique_ptr<ChildProcess> process_;
  int port_ = 0, metrics_port_ = 0;
};

// nginx in the foreground (daemon off) with its prefix, pid file, logs and
// temp paths in a temporary folder.
class Balancer {
 public:
  static bool Available() { return ::access(SCN_NGINX_BIN, X_OK) == 0; }

  explicit Balancer(const std::vector<std::string>& upstreams) : dir_(MakeTempDir("scn_nginx")) {
    port_ = FreeLoopbackPort();
    std::string cmd = std::string(SCN_PYTHON) + " " + SCN_NGINX_RENDER +
                      " --listen 127.0.0.1:" + std::to_string(port_) + " --run-dir " + dir_ +
                      " -o " + dir_ + "/nginx.conf";
    for (const auto& u : upstreams) cmd += " --server " + u;
    if (std::system(cmd.c_str()) != 0) {
      port_ = 0;
      return;
    }
    process_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{SCN_NGINX_BIN, "-p", dir_, "-c", dir_ + "/nginx.conf", "-e",
                                 dir_ + "/error.log", "-g", "daemon off;"},
        dir_ + "/stdout.log");
    const auto deadline = Clock::now() + 10s;
    while (Clock::now() < deadline && process_->running() && !Accepts(port_))
      std::this_thread::sleep_for(20ms);
  }
  bool ok() { return port_ > 0 && process_ && process_->running() && Accepts(port_); }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const {
    return ReadFile(dir_ + "/stdout.log") + ReadFile(dir_ + "/error.log") +
           ReadFile(dir_ + "/access.log");
  }

 private:
  std::string dir_;
  int port_ = 0;
  std::unique_ptr<ChildProcess> process_;
};

}  // namespace scn::scaleout_testing
