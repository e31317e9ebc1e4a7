// The HTTP endpoint for Prometheus and load balancers:
//   GET /metrics  -> 200, Prometheus text format (prometheus-cpp's serializer)
//   GET /healthz  -> 200 "ok" while serving, 503 "draining" otherwise
//   anything else -> 404 (405 for methods other than GET and HEAD)
//
// One event loop (poll) over non-blocking sockets, one request per
// connection. Every connection has a deadline for its whole request and
// another for its whole response (`request_timeout_ms` each): a client
// sending a byte a second is dropped at the deadline, and idle sockets
// cost a file descriptor, not a thread. At `max_connections` the oldest
// connection is dropped to admit a new one, so a flood of idle sockets
// cannot lock probes out.
//
// Why not prometheus-cpp's exposer: it runs on civetweb, whose Debian build
// creates its threads with 100 KiB stacks, and pthread_create refuses those
// (EINVAL) in a process whose static TLS is larger, as it is with libtorch
// and OpenBLAS linked; and a thread per connection is what lets idle
// sockets block the endpoint in the first place.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace scn::service {

struct MetricsHttpOptions {
  int max_connections = 256;
  int request_timeout_ms = 2000;
};

class MetricsHttpServer {
 public:
  // Listens on host:port (port 0: any free port). Unavailable when the
  // address cannot be bound.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& host, int port, const MetricsHttpOptions& options,
      std::function<std::string()> render_metrics, std::function<bool()> serving);
  ~MetricsHttpServer();
  int port() const { return port_; }
  // Stops listening, closes every connection and joins the loop; safe to
  // call twice.
  void Stop();

 private:
  struct Connection;
  MetricsHttpServer() = default;
  void Loop();
  void Accept();
  // Reads what is there; true when the connection is finished (closed).
  bool Read(Connection* c);
  bool Write(Connection* c);
  // The response to a request line ("GET /path HTTP/1.1").
  std::string Respond(const std::string& line) const;

  MetricsHttpOptions options_;
  std::function<std::string()> render_;
  std::function<bool()> serving_;
  int listen_fd_ = -1;
  int wake_[2] = {-1, -1};  // self-pipe that interrupts poll on Stop
  int port_ = 0;
  std::thread thread_;
  std::atomic<bool> stopped_{false};
};

}  // namespace scn::service
