// Server configuration: every field is a command-line flag and an
// environment variable (SCN_ + the flag name in capitals, dashes as
// underscores: --max-batch-poses is SCN_MAX_BATCH_POSES); a flag given on the
// command line wins over the environment.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace CLI {
class App;
}

namespace scn::service {

struct ServerConfig {
  // Network.
  std::string listen = "0.0.0.0:50051";         // gRPC host:port (port 0: any free port)
  std::string metrics_listen = "0.0.0.0:9090";  // HTTP /metrics; empty: off
  std::string port_file;  // written once listening: "grpc=PORT\nmetrics=PORT\n"
  std::string tls_cert;   // PEM; with tls_key enables TLS
  std::string tls_key;
  std::string tls_client_ca;  // PEM; when set, clients must present a certificate
  std::string auth_token;     // bearer token required in "authorization"; empty: none
  std::string auth_token_file;

  // Checkers.
  std::vector<std::string> checkers = {"point-distance"};
  std::string default_checker;  // empty: the first of `checkers`
  std::string model_path;       // learned checker's model file
  double pd_clearance = 0.01;
  int64_t pd_max_object_points = 1024;
  int checker_threads = 0;
  std::vector<std::string> checker_params;  // key=value

  // Robot queries.
  bool robot = true;
  int robot_points_per_link = 1024;
  std::string robot_meshes;  // empty: built-in link model

  // Batching and queues.
  int workers = 2;
  int upload_workers = 1;
  int64_t max_batch_poses = 4096;
  int64_t max_batch_delay_us = 200;
  bool batch_wait_when_idle = false;
  int64_t max_queued_requests = 4096;
  int64_t max_queued_poses = int64_t{1} << 23;
  int max_queued_uploads = 64;
  int max_inflight_per_stream = 32;
  // Bytes of streamed upload chunks buffered across all open upload streams
  // (RESOURCE_EXHAUSTED beyond): bounds what open streams can hold.
  int64_t max_upload_buffer_bytes = int64_t{256} << 20;

  // Limits.
  int64_t max_cloud_points = 2'000'000;
  int64_t max_poses_per_request = 1'000'000;
  int64_t max_configs_per_request = 100'000;
  int64_t max_checks_per_request = 1'000'000;  // trajectory queries' interpolated checks
  int64_t max_message_bytes = 64 << 20;

  // HTTP/2, per client connection: streams open at once, and the keepalive
  // policy (the server pings idle connections every keepalive_time_ms and
  // drops them when no answer comes within keepalive_timeout_ms; a client
  // pinging more often than every min_client_ping_ms is sent GOAWAY).
  int max_concurrent_streams = 100;
  int64_t keepalive_time_ms = 60'000;
  int64_t keepalive_timeout_ms = 20'000;
  int64_t min_client_ping_ms = 10'000;

  // The /metrics and /healthz endpoint: connections held at once, and how
  // long a client has to send its whole request (and to read the response).
  int metrics_max_connections = 256;
  int metrics_request_timeout_ms = 2000;

  // Cache.
  int64_t cache_bytes = int64_t{1} << 30;

  // Operations.
  std::string replica_name;  // in ServerInfo; empty: the host name
  std::string log_level = "info";
  bool log_requests = true;
  int64_t drain_grace_ms = 1000;        // NOT_SERVING but still answering, for load balancers
  int64_t shutdown_timeout_ms = 10000;  // then in-flight work gets this long to finish
};

// Adds every flag (with its environment variable) to `app`, writing into
// `config`.
void AddServerFlags(CLI::App* app, ServerConfig* config);

// InvalidArgument naming the first bad setting; reads auth_token_file.
absl::Status FinalizeConfig(ServerConfig* config);

}  // namespace scn::service
