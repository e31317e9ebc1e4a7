// A minimal HTTP/1.1 server for the metrics endpoint: one thread, one
// request per connection, GET only.
//   GET /metrics  -> 200, Prometheus text format
//   GET /healthz  -> 200 "ok" while serving, 503 "draining" otherwise
//   anything else -> 404 (405 for other methods)
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace scn::service {

class MetricsHttpServer {
 public:
  // Listens on host:port (port 0: any free port).
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& host, int port, std::function<std::string()> render_metrics,
      std::function<bool()> serving);
  ~MetricsHttpServer();
  int port() const { return port_; }
  void Stop();

 private:
  MetricsHttpServer() = default;
  void Loop();
  void Handle(int fd);
  int listen_fd_ = -1;
  int wake_[2] = {-1, -1};  // self-pipe that interrupts poll on Stop
  int port_ = 0;
  std::function<std::string()> render_;
  std::function<bool()> serving_;
  std::thread thread_;
  std::atomic<bool> stopped_{false};
};

}  // namespace scn::service
