// The collision service (scn.collision.v1.CollisionService) and the server
// around it: checkers loaded by name, the encoding cache, the dynamic
// batcher, grpc.health.v1, server reflection, Prometheus metrics, TLS and
// bearer-token auth, graceful shutdown.
//
// Threading: RPC handlers run on gRPC's callback threads and never do
// engine work there: uploads go to a small upload pool, queries to the
// batcher's workers, which complete the RPCs.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/checkers/catalogue.h"
#include "server/config.h"
#include "server/encoding_cache.h"

namespace grpc {
class Channel;
}

namespace scn::service {

class CollisionServer {
 public:
  // Loads the configured checkers from `registry` (server/checker_params.h
  // maps the flags to their parameters), then listens.
  // InvalidArgument for a bad configuration, the factory's status for a
  // checker that fails to load, Unavailable when the address is taken.
  static absl::StatusOr<std::unique_ptr<CollisionServer>> Start(
      ServerConfig config, const checkers::CheckerCatalogue& registry);
  ~CollisionServer();  // Shutdown with no grace if still running

  int port() const;          // the bound gRPC port
  int metrics_port() const;  // -1 when metrics are off
  // A channel to this server that skips the network (tests, embedding).
  std::shared_ptr<grpc::Channel> InProcessChannel();
  std::string RenderMetrics() const;
  CacheStats cache_stats() const;
  bool serving() const;

  // Graceful shutdown: health turns NOT_SERVING at once; requests are still
  // answered for `grace`; then streams stop reading, answer what they have
  // accepted and close with UNAVAILABLE, new RPCs are refused, and work
  // still running after `timeout` is cancelled. Returns when everything has
  // stopped; safe to call twice (the second call waits for the first).
  void Shutdown(std::chrono::milliseconds grace, std::chrono::milliseconds timeout);
  // The configured --drain-grace-ms and --shutdown-timeout-ms.
  void Shutdown();
  // Blocks until Shutdown has finished.
  void Wait();

  class Impl;

 private:
  explicit CollisionServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn::service
