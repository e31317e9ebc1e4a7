// The loopback scale-out tests' processes (core/common/child_process.h):
// scn_server replicas (ports picked by the server, read back from
// --port-file) and an nginx balancer run as the current user from a config
// rendered from deploy/nginx/scn-balancer.conf.in into a temporary prefix.
// Both are killed (not drained) when they go.
#pragma once

#include <netinet/in.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/common/child_process.h"
#include "tests/common/test_files.h"
#include "tests/service/loopback.h"

namespace scn::scaleout_testing {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

using testing::MakeTempDir;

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
    auto started = ChildProcess::Start(std::move(args), dir_ + "/server.log", port_file, 30s);
    if (started.ok()) process_ = std::move(*started);
  }
  ~Replica() {
    if (process_) process_->Kill();
  }
  bool ok() { return process_ && process_->Running(); }
  const std::string& name() const { return name_; }
  int port() const { return process_ ? process_->port() : 0; }
  std::string target() const { return "127.0.0.1:" + std::to_string(port()); }
  std::string log() const { return testing::ReadFileOrEmpty(dir_ + "/server.log"); }
  ChildProcess& process() { return *process_; }

 private:
  std::string name_, dir_;
  std::unique_ptr<ChildProcess> process_;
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
    auto started = ChildProcess::Start({SCN_NGINX_BIN, "-p", dir_, "-c", dir_ + "/nginx.conf", "-e",
                                        dir_ + "/error.log", "-g", "daemon off;"},
                                       dir_ + "/stdout.log");
    if (!started.ok()) return;
    process_ = std::move(*started);
    const auto deadline = Clock::now() + 10s;
    while (Clock::now() < deadline && process_->Running() && !Accepts(port_))
      std::this_thread::sleep_for(20ms);
  }
  ~Balancer() {
    if (process_) process_->Kill();
  }
  bool ok() { return port_ > 0 && process_ && process_->Running() && Accepts(port_); }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const {
    return testing::ReadFileOrEmpty(dir_ + "/stdout.log") +
           testing::ReadFileOrEmpty(dir_ + "/error.log") +
           testing::ReadFileOrEmpty(dir_ + "/access.log");
  }

 private:
  std::string dir_;
  int port_ = 0;
  std::unique_ptr<ChildProcess> process_;
};

}  // namespace scn::scaleout_testing
